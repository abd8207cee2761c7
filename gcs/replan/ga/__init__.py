"""The paper's Fast-Start Adaptive GA (Algorithms 1-4, modifications A-E) and its vanilla form."""

from gcs.replan.ga.mods import Mods as Mods
from gcs.replan.ga.params import GAParams as GAParams
from gcs.replan.ga.result import GAResult as GAResult
from gcs.replan.ga.result import GenerationStats as GenerationStats
from gcs.replan.ga.solver import solve_ga as solve_ga
