from __future__ import annotations

import pytest

from gcs.replan.ga import GAParams, Mods


def test_defaults_are_table_1() -> None:
    """The default parameters are the paper's Table 1."""
    p = GAParams()
    assert (p.generations, p.population_size, p.improvement_iterations, p.resets_to_halt) == (
        100, 1000, 25, 3)
    assert (p.crossover_rate, p.mutation_rate, p.elitism_rate, p.alpha, p.beta) == (
        1.0, 0.3, 0.3, 0.05, 0.02)
    assert p.cutoff_m == 60.0


@pytest.mark.parametrize("kwargs", [
    {"generations": 0}, {"population_size": 1}, {"improvement_iterations": 0},
    {"resets_to_halt": -1}, {"crossover_rate": 1.5}, {"mutation_rate": -0.1},
    {"elitism_rate": 2.0}, {"alpha": -0.05}, {"cutoff_m": 0.0}, {"distance_floor_m": -1.0},
    {"mutation_bounds": (0.6, 0.2)}, {"generations": 2.5},
])
def test_bad_params_raise(kwargs: dict[str, object]) -> None:
    """Out-of-range or mistyped parameters raise ValueError at construction."""
    with pytest.raises(ValueError):
        GAParams(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(("text", "canonical"), [
    ("ABCDE", "ABCDE"), ("ab", "AB"), ("DCBA", "ABCD"), ("vanilla", "vanilla"),
    ("none", "vanilla"), ("E", "E"),
])
def test_mods_parse_to_canonical_string(text: str, canonical: str) -> None:
    """Mods parse letters in any order and case; str() is the canonical form."""
    assert str(Mods.parse(text)) == canonical


@pytest.mark.parametrize("text", ["ABF", "AA", "vanila"])
def test_mods_reject_unknown_letters(text: str) -> None:
    """Unknown or repeated modification letters raise ValueError."""
    with pytest.raises(ValueError):
        Mods.parse(text)
