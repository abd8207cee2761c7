"""GA parameters: the paper's Table 1, plus what the paper leaves open (docs/ga-choices.md)."""

from __future__ import annotations

from dataclasses import dataclass


def _check_range(name: str, value: float, low: float, high: float) -> None:
    if not low <= value <= high:
        raise ValueError(f"{name} must be in [{low}, {high}], got {value}")


def _check_bounds(name: str, bounds: tuple[float, float]) -> None:
    low, high = bounds
    if not 0.0 <= low <= high <= 1.0:
        raise ValueError(f"{name} must satisfy 0 <= low <= high <= 1, got {bounds}")


@dataclass(frozen=True, slots=True, kw_only=True)
class GAParams:
    """Validated, frozen GA parameters; the defaults are Table 1's."""

    generations: int = 100  # theta_N
    population_size: int = 1000  # theta_size
    improvement_iterations: int = 25  # theta_I
    resets_to_halt: int = 3  # theta_reset
    crossover_rate: float = 1.0  # theta_xrate
    mutation_rate: float = 0.3  # theta_mrate
    elitism_rate: float = 0.3  # theta_erate
    alpha: float = 0.05  # crossover and mutation step
    beta: float = 0.02  # elitism step
    # Modification A's distance c to the original trajectory (60 m in the paper's Figure 4).
    cutoff_m: float = 60.0
    # Algorithm 1's value w_R / dist(T) is infinite for originals (they lie on T); 5 m is the finest
    # path-point spacing of T in the paper, below which "distance to T" is not resolved.
    distance_floor_m: float = 5.0
    # Algorithm 4 line 11 restarts above 0.75 similarity; the text's 0.5 marks "low diversity"
    # for the adaptive rates (docs/ga-choices.md).
    restart_similarity: float = 0.75
    low_diversity_similarity: float = 0.5
    # "Improving" for the adaptive rates: the best improved within this many generations.
    improving_window: int = 1
    crossover_bounds: tuple[float, float] = (0.2, 1.0)
    mutation_bounds: tuple[float, float] = (0.05, 1.0)
    elitism_bounds: tuple[float, float] = (0.05, 0.6)

    def __post_init__(self) -> None:
        for name in ("generations", "population_size", "improvement_iterations", "resets_to_halt",
                     "improving_window"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if self.population_size < 2:
            raise ValueError(f"population_size must be at least 2, got {self.population_size}")
        for name in ("crossover_rate", "mutation_rate", "elitism_rate", "alpha", "beta",
                     "restart_similarity", "low_diversity_similarity"):
            _check_range(name, float(getattr(self, name)), 0.0, 1.0)
        for name in ("crossover_bounds", "mutation_bounds", "elitism_bounds"):
            bounds = tuple(getattr(self, name))
            if len(bounds) != 2:
                raise ValueError(f"{name} must be (low, high), got {bounds}")
            object.__setattr__(self, name, (float(bounds[0]), float(bounds[1])))
            _check_bounds(name, getattr(self, name))
        if not self.cutoff_m > 0:
            raise ValueError(f"cutoff_m must be positive, got {self.cutoff_m}")
        if not self.distance_floor_m > 0:
            raise ValueError(f"distance_floor_m must be positive, got {self.distance_floor_m}")
