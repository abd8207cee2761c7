"""Algorithm 4: the Fast-Start Adaptive GA main loop (each modification switchable)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs.replan.ga.diversity import similarity
from gcs.replan.ga.evaluate import Evaluation, Masks, Space, evaluate
from gcs.replan.ga.mods import Mods
from gcs.replan.ga.operators import crossover, mutate, select_parents
from gcs.replan.ga.params import GAParams
from gcs.replan.ga.population import fast_start_population, random_population
from gcs.replan.ga.rates import Rates, adapt_rates, classify, initial_rates
from gcs.replan.ga.result import GenerationStats
from gcs.replan.ga.target import target_fitness

_TIE = 1e-9


@dataclass(frozen=True, slots=True, kw_only=True)
class Best:
    """C*: its mask, fitness and utilisation (share of the tightest limit used)."""

    mask: Masks
    fitness: float
    utilisation: float


def better_candidate(best: Best | None, population: Masks, ev: Evaluation) -> Best | None:
    """Lines 26-27: the new C* if the generation's best C-hat replaces it, else None.

    C-hat is the fittest feasible candidate, the least utilised among equals. It replaces C* when
    it is fitter, or equally fit and uses less: R(C-hat) < R(C*) compares the utilisation of the
    tightest resource, max_k R_k / r_max_k, so the safer plan wins a tie.
    """
    feasible = np.flatnonzero(ev.feasible)
    if len(feasible) == 0:
        return None
    top = ev.fitness[feasible].max()
    ties = feasible[ev.fitness[feasible] >= top - _TIE]
    k = int(ties[np.argmin(ev.utilisation[ties])])
    hat = Best(mask=population[k].copy(), fitness=float(ev.fitness[k]),
               utilisation=float(ev.utilisation[k]))
    if best is None or hat.fitness > best.fitness + _TIE:
        return hat
    if abs(hat.fitness - best.fitness) <= _TIE and hat.utilisation < best.utilisation - _TIE:
        return hat
    return None


def distinct_elites(population: Masks, fitness: NDArray[np.float64],
                    n_elite: int) -> NDArray[np.int64]:
    """Line 18: the top ``n_elite`` candidates by fitness, each distinct mask at most once.

    Duplicates (elites already copied, children rejected back to a parent) would otherwise fill
    the elite share with copies of one plan; fewer distinct elites leave more room for offspring.
    """
    by_fitness = np.argsort(-fitness, kind="stable")
    packed = np.packbits(population[by_fitness], axis=1)
    if packed.shape[1] <= 8:
        # Up to 64 columns: one uint64 per mask, so the unique is a plain integer sort.
        words = np.zeros((len(packed), 8), dtype=np.uint8)
        words[:, : packed.shape[1]] = packed
        _, first = np.unique(words.view(np.uint64).ravel(), return_index=True)
    else:
        _, first = np.unique(packed, axis=0, return_index=True)
    return by_fitness[np.sort(first)[:n_elite]]


def _next_generation(space: Space, population: Masks, ev: Evaluation, rates: Rates,
                     rng: np.random.Generator) -> tuple[Masks, Evaluation]:
    """Lines 18-25: elites, fitness-weighted parents, crossover, mutation."""
    size = len(population)
    n_elite = min(size, max(1, int(rates.elitism * size)))
    elite = distinct_elites(population, ev.fitness, n_elite)
    pairs = select_parents(ev.fitness, size - n_elite, rng)
    children, child_ev = crossover(space, population[pairs[:, 0]], population[pairs[:, 1]],
                                   rates.crossover, rng, eval_a=ev.take(pairs[:, 0]))
    children, child_ev = mutate(space, children, rates.mutation, rng, ev=child_ev)
    return (np.concatenate([population[elite], children]),
            Evaluation.concat([ev.take(elite), child_ev]))


@dataclass(frozen=True, slots=True, kw_only=True)
class Run:
    """What one run of Algorithm 4 leaves: C* (None if nothing feasible was seen) and its trace."""

    best: Best | None
    target: float
    restarts: int
    stop_reason: str
    history: tuple[GenerationStats, ...]


def evolve(space: Space, *, params: GAParams, mods: Mods, rng: np.random.Generator,
           t0: float, deadline_s: float | None, n_gen: int, first_generation: int = 1,
           on_generation: Callable[[GenerationStats], None] | None = None,
           seeds: Masks | None = None) -> Run:
    """Algorithm 4 (lines 1-35); ``t0`` and ``deadline_s`` are perf_counter wall-clock times.

    ``seeds`` (not in the paper): plans found by another search, which take the first places of
    the initial population (restarts draw theirs afresh; C* keeps the best seed).
    """
    target = target_fitness(space)
    stop_at_s = None if deadline_s is None else t0 + deadline_s

    def initial() -> Masks:
        if mods.fast_start:
            return fast_start_population(space, params.population_size, params.distance_floor_m,
                                         rng, stop_at_s=stop_at_s)
        return random_population(space, params.population_size, rng)

    population = initial()
    if seeds is not None and len(seeds):
        population[: min(len(seeds), len(population))] = seeds[: len(population)]
    ev = evaluate(space, population)
    # Anytime: the initial population's best counts, so an early deadline still returns a plan.
    best = better_candidate(None, population, ev)
    rates = initial_rates(params)
    since_improvement, resets, restarts = 1, 0, 0
    history: list[GenerationStats] = []
    stop_reason = "generations"
    # A generation starts only if it should end by the deadline (at the last one's duration),
    # so a run with a deadline ends within it rather than a generation past it.
    last_generation_s = 0.0
    for j in range(first_generation, first_generation + n_gen):
        started_s = time.perf_counter()
        if deadline_s is not None and started_s - t0 + last_generation_s >= deadline_s:
            stop_reason = "deadline"
            break
        mean_fitness = float(ev.fitness.mean())
        delta = similarity(population)
        plateau = since_improvement % params.improvement_iterations == 0
        regime = None
        restarted = False
        if mods.restart and (plateau or (delta > params.restart_similarity
                                         and mean_fitness < target)):
            resets += 1
            restarts += 1
            # Line 14 halts right after the theta_reset-th restart, so its population is not built.
            if mods.early_stop and resets >= params.resets_to_halt:
                stop_reason = "restarts"
                break
            population = initial()
            ev = evaluate(space, population)
            restarted = True
        elif mods.early_stop and not mods.restart and plateau:
            stop_reason = "early_stop"
            break
        elif mods.adaptive:
            regime = classify(mean_fitness=mean_fitness, target=target, similarity=delta,
                              since_improvement=since_improvement, params=params)
            rates = adapt_rates(rates, regime, params)
        population, ev = _next_generation(space, population, ev, rates, rng)
        new_best = better_candidate(best, population, ev)
        if new_best is not None:
            best, since_improvement, resets = new_best, 1, 0
        else:
            since_improvement += 1
        stats = GenerationStats(
            generation=j, best_fitness=0.0 if best is None else best.fitness,
            mean_fitness=float(ev.fitness.mean()), similarity=delta,
            crossover_rate=rates.crossover, mutation_rate=rates.mutation,
            elitism_rate=rates.elitism, regime=None if regime is None else regime.name,
            restarted=restarted, elapsed_s=time.perf_counter() - t0,
        )
        history.append(stats)
        if on_generation is not None:
            on_generation(stats)
        last_generation_s = time.perf_counter() - started_s
    return Run(best=best, target=target, restarts=restarts, stop_reason=stop_reason,
               history=tuple(history))
