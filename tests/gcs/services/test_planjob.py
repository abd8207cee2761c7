"""The search budget a job gets (deadline from receipt, queueing and upload included), the cost
model it is computed with, and run_job keeping to the stop time it is given."""

from __future__ import annotations

import math
import time

import pytest

from gcs.replan.build import situation_from_scenario
from gcs.services.planjob import CostModel, _meets, run_job, search_budget, warm_up
from gcs.services.situation import PlanJob, PlanSettings
from missions.graph import clear_static_cache, static_cache_len
from missions.items import Flavour
from missions.scenario import Scenario

COST = CostModel(build_s=0.08, overhead_s=0.02, upload_s=0.1, min_search_s=0.02)  # fixed 0.1


def budget(deadlines: list[float], *, busy: list[float] | None = None, workers: int = 1,
           cost: CostModel = COST, cap: float = 5.0) -> float:
    return search_budget(now_s=0.0, deadlines_s=deadlines, busy_until_s=busy or [],
                         workers=workers, cost=cost, max_search_s=cap)


def test_alone_a_job_searches_until_its_deadline_less_build_overhead_and_upload() -> None:
    """No queue: 1.5 s from receipt = 0.1 s on the worker besides the search + 0.1 s upload."""
    assert budget([1.5]) == pytest.approx(1.3, abs=1e-3)


def test_alone_the_search_is_capped() -> None:
    """A far deadline does not buy more than max_search_s."""
    assert budget([60.0], cap=1.5) == 1.5


def test_a_queue_shrinks_the_search_so_every_job_makes_its_deadline() -> None:
    """Three jobs due at 1.5 s on one worker: each may take (1.5 - 0.1 upload) / 3 on the worker,
    so 0.3667 s of search; every one of them is then on time, and a longer search is not."""
    s = budget([1.5, 1.5, 1.5])
    assert s == pytest.approx((1.4 / 3) - 0.1, abs=1e-3)
    kw = {"now_s": 0.0, "deadlines_s": [1.5] * 3, "busy_until_s": [], "workers": 1,
          "cost": COST}
    assert all(_meets(s, **kw))  # type: ignore[arg-type]
    assert not all(_meets(s + 0.01, **kw))  # type: ignore[arg-type]


def test_two_workers_share_the_queue() -> None:
    """Four jobs due at 1.5 s on two free workers: two rounds, 0.7 s each on the worker."""
    assert budget([1.5] * 4, workers=2) == pytest.approx(0.6, abs=1e-3)


def test_a_busy_worker_counts_until_its_job_should_end() -> None:
    """Two workers, one busy until 1.0 s: the second queued job goes to whichever frees first."""
    s = budget([1.5, 1.5], workers=2, busy=[1.0])
    # Job 0 on the free worker ends at 0.1 + s; job 1 starts at min(0.1 + s, 1.0) and must end
    # by 1.4 (upload 0.1): 0.2 + 2 s <= 1.4, so s = 0.6 (job 0 ends at 0.7, before 1.0).
    assert s == pytest.approx(0.6, abs=1e-3)
    # Busy only until 0.3 s: job 1 starts there and ends 0.4 + s <= 1.4, so s = 1.0.
    assert budget([1.5, 1.5], workers=2, busy=[0.3]) == pytest.approx(1.0, abs=1e-3)


def test_a_job_past_hope_searches_the_minimum() -> None:
    """Its own deadline cannot be met even with the shortest search: the plan comes soonest."""
    assert budget([0.15]) == COST.min_search_s


def test_a_hopeless_queued_job_does_not_drag_the_others_down() -> None:
    """A queued job that misses even if everyone searched the minimum is left out of the sum."""
    alone = budget([1.5])
    assert budget([1.5, 0.2]) == pytest.approx(alone, abs=1e-3)


def test_the_budget_never_goes_below_the_minimum_or_above_the_cap() -> None:
    """Twenty jobs due together on one worker: most cannot make it; the search is the minimum."""
    assert budget([1.5] * 20) >= COST.min_search_s
    assert budget([1.5] * 20) <= 5.0


@pytest.mark.parametrize("kwargs", [{"workers": 0}, {"deadlines": []}])
def test_search_budget_refuses_nonsense(kwargs: dict[str, object]) -> None:
    """No worker, or no job to dispatch: ValueError."""
    deadlines = kwargs.get("deadlines", [1.5])
    with pytest.raises(ValueError):
        budget(deadlines, workers=int(kwargs.get("workers", 1)))  # type: ignore[arg-type]


def test_cost_model_believes_a_slower_measurement_faster_than_a_quicker_one() -> None:
    """Up by alpha_up of the gap, down by alpha; NaN and negative measurements are ignored."""
    m = CostModel(build_s=0.1, overhead_s=0.0, upload_s=0.1, alpha=0.2, alpha_up=0.5)
    assert CostModel().alpha_up > CostModel().alpha
    assert m.learn_job(build_s=0.3, overhead_s=0.0).build_s == pytest.approx(0.2)
    assert m.learn_job(build_s=0.0, overhead_s=0.0).build_s == pytest.approx(0.08)
    assert m.learn_upload(math.nan).upload_s == 0.1
    assert m.learn_upload(-1.0).upload_s == 0.1
    assert m.learn_upload(0.5).upload_s == pytest.approx(0.3)


@pytest.mark.parametrize("field,value", [("build_s", -0.1), ("upload_s", math.inf),
                                         ("alpha", 0.0), ("alpha_up", 1.5)])
def test_cost_model_refuses_bad_values(field: str, value: float) -> None:
    """Negative or non-finite times, and rates outside (0, 1], are refused at construction."""
    with pytest.raises(ValueError, match=field):
        CostModel(**{field: value})  # type: ignore[arg-type]


def test_run_job_keeps_to_the_stop_time_it_is_given(default_scenario: Scenario) -> None:
    """A stop time already past: the search gets the minimum and the anytime GA still returns a
    feasible plan for the scenario's one-shot replanning point."""
    job = PlanJob(system_id=3, request_id=7, scenario=default_scenario,
                  situation=situation_from_scenario(default_scenario), settings=PlanSettings(),
                  flavour=Flavour.PX4, reached=(), deadline_at_s=time.monotonic() + 1.5)
    result = run_job(job, time.monotonic())
    assert result.budget_s == pytest.approx(COST.min_search_s)
    assert result.feasible and result.rows
    assert (result.system_id, result.request_id) == (3, 7)


@pytest.mark.parametrize("solver", ["ga+ls", "greedy"])
def test_run_job_plans_with_the_other_solvers_gcs_plan_offers(default_scenario: Scenario,
                                                               solver: str) -> None:
    """The daemon's jobs take any solver of gcs.solvers, not only the GA (gcs serve --solver)."""
    job = PlanJob(system_id=1, request_id=1, scenario=default_scenario,
                  situation=situation_from_scenario(default_scenario),
                  settings=PlanSettings(solver=solver), flavour=Flavour.PX4, reached=(),
                  deadline_at_s=time.monotonic() + 1.5)
    result = run_job(job, time.monotonic() + 0.5)
    assert result.feasible and result.rows


def test_warming_a_worker_with_the_environment_caches_its_visibility_graph(
        default_scenario: Scenario) -> None:
    """A worker warmed with the scenario's environment already holds its static graph, so the
    first request's build is a warm one; warmed without it, nothing is cached."""
    clear_static_cache()
    assert warm_up() is False and static_cache_len() == 0
    assert warm_up(default_scenario.environment) is True
    assert static_cache_len() == 1
