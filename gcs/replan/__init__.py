"""The planner core: pure (stdlib, numpy, scipy, missions only)."""

from gcs.replan.problem import ReplanProblem as ReplanProblem
from gcs.replan.problem import Resources as Resources
