"""The GA's frozen outputs: one record per generation and the final result."""

from __future__ import annotations

from dataclasses import dataclass

from missions.resources import Resources


@dataclass(frozen=True, slots=True, kw_only=True)
class GenerationStats:
    """State after one generation; ``regime`` is None when the rates are fixed (no C)."""

    generation: int
    best_fitness: float
    mean_fitness: float
    similarity: float
    crossover_rate: float
    mutation_rate: float
    elitism_rate: float
    regime: str | None
    restarted: bool
    elapsed_s: float


@dataclass(frozen=True, slots=True, kw_only=True)
class GAResult:
    """The best candidate C* as a route of node indices between start and goal.

    ``stop_reason``: "generations", "deadline", "early_stop" (D without E: theta_I generations
    without improvement) or "restarts" (theta_reset restarts without improvement).
    """

    route: list[int]
    reward: float
    resources: Resources
    feasible: bool
    generations: int
    runtime_s: float
    restarts: int
    target_fitness: float
    stop_reason: str
    mods: str
    history: tuple[GenerationStats, ...]

    def summary(self) -> str:
        state = "feasible" if self.feasible else "NO feasible plan"
        return (f"GA[{self.mods}] reward {self.reward:g} ({state}), {len(self.route)} waypoints, "
                f"{self.generations} generations, {self.restarts} restarts, "
                f"{self.runtime_s:.3f} s, stop: {self.stop_reason}")
