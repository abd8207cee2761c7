"""The risk study: safe-return rate against the planner's safety margin, on the same draws.

The paper flew plans of reward 43, 42 and 41 five times each and got home 1, 5 and 5 times:
the estimates were optimistic, and only a margin buys that back. Each margin here is applied as
given (not floored at the agent's), so margins below the agent's own can be seen too. The
default chosen is the smallest margin whose safe-return rate is no worse than RTL's on the same
draws, the baseline a replanner must not fall below.

Every margin flies the same draws, and the engine flies each draw's rtl and replan flights as
one job: they share the flight up to the agent's first action, so a margin costs only what
follows it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from campaigns.cosim import CosimSettings, FlightResult
from campaigns.engine import Progress, Task, run_tasks
from campaigns.policies import CampaignPolicy
from campaigns.results import t_mean, wilson

DEFAULT_MARGINS = (0.08, 0.16, 0.20, 0.24, 0.30)


@dataclass(frozen=True, slots=True, kw_only=True)
class RiskPoint:
    margin_frac: float  # NaN for the RTL baseline
    flights: int
    safe: int
    safe_rate: float
    safe_low: float
    safe_high: float
    reward_mean: float
    reward_low: float
    reward_high: float


def risk_tasks(seeds: Sequence[int], margins: Sequence[float],
               settings: CosimSettings | None = None) -> list[Task]:
    base = settings or CosimSettings()
    tasks = [Task(seed=s, policy=CampaignPolicy.RTL, settings=base) for s in seeds]
    for m in margins:
        planner = dataclasses.replace(base.planner, gcs_margin_frac=m, floor_at_agent_margin=False)
        s = dataclasses.replace(base, planner=planner)
        tasks += [Task(seed=seed, policy=CampaignPolicy.REPLAN, settings=s) for seed in seeds]
    return tasks


def risk_points(tasks: Sequence[Task], results: Sequence[FlightResult]) -> list[RiskPoint]:
    groups: dict[float | None, list[FlightResult]] = {}
    for t, r in zip(tasks, results, strict=True):
        key = None if t.policy is CampaignPolicy.RTL else t.settings.planner.gcs_margin_frac
        groups.setdefault(key, []).append(r)
    points = []
    for key, group in groups.items():
        s = wilson(sum(r.safe for r in group), len(group))
        w = t_mean(r.reward for r in group)
        points.append(RiskPoint(margin_frac=float("nan") if key is None else key,
                                flights=len(group), safe=sum(r.safe for r in group),
                                safe_rate=s.value, safe_low=s.low, safe_high=s.high,
                                reward_mean=w.value, reward_low=w.low, reward_high=w.high))
    return points


def choose_margin(points: Sequence[RiskPoint]) -> float:
    """The smallest margin at least as safe as RTL; the largest tried if none is."""
    rtl = next(p for p in points if p.margin_frac != p.margin_frac)
    tried = sorted((p for p in points if p.margin_frac == p.margin_frac),
                   key=lambda p: p.margin_frac)
    for p in tried:
        if p.safe_rate >= rtl.safe_rate:
            return p.margin_frac
    return tried[-1].margin_frac


def risk_table(points: Sequence[RiskPoint]) -> str:
    """Markdown: rtl first, then the margins in increasing order."""
    ordered = sorted(points, key=lambda p: -1.0 if p.margin_frac != p.margin_frac
                     else p.margin_frac)
    lines = ["| planner margin | safe returns | safe rate (95 % Wilson) | reward (95 % t) |",
             "|---|---|---|---|"]
    for p in ordered:
        name = "rtl (reference)" if p.margin_frac != p.margin_frac else f"{p.margin_frac:.2f}"
        lines.append(f"| {name} | {p.safe}/{p.flights} | {p.safe_rate:.3f} "
                     f"[{p.safe_low:.3f}, {p.safe_high:.3f}] | {p.reward_mean:.1f} "
                     f"[{p.reward_low:.1f}, {p.reward_high:.1f}] |")
    return "\n".join(lines)


def run_risk(seeds: Sequence[int], margins: Sequence[float] = DEFAULT_MARGINS, *,
             settings: CosimSettings | None = None, workers: int | None = None,
             cluster: str | None = None, progress: Progress | None = None
             ) -> tuple[list[Task], list[FlightResult], list[RiskPoint]]:
    tasks = risk_tasks(seeds, margins, settings)
    results = run_tasks(tasks, workers=workers, cluster=cluster, progress=progress)
    return tasks, results, risk_points(tasks, results)


def plot_risk(points: Sequence[RiskPoint], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tried = sorted((p for p in points if p.margin_frac == p.margin_frac),
                   key=lambda p: p.margin_frac)
    rtl = next(p for p in points if p.margin_frac != p.margin_frac)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    m = [100 * p.margin_frac for p in tried]
    a.errorbar(m, [p.safe_rate for p in tried], capsize=3, marker="o", label="replan",
               yerr=[[max(p.safe_rate - p.safe_low, 0.0) for p in tried],
                     [max(p.safe_high - p.safe_rate, 0.0) for p in tried]])
    a.axhspan(rtl.safe_low, rtl.safe_high, color="grey", alpha=0.3, label="rtl (95 %)")
    a.set_xlabel("planner safety margin (%)")
    a.set_ylabel("safe-return rate")
    a.legend()
    b.errorbar(m, [p.reward_mean for p in tried], capsize=3, marker="o",
               yerr=[[max(p.reward_mean - p.reward_low, 0.0) for p in tried],
                     [max(p.reward_high - p.reward_mean, 0.0) for p in tried]])
    b.axhline(rtl.reward_mean, color="grey", label="rtl")
    b.set_xlabel("planner safety margin (%)")
    b.set_ylabel("reward of waypoints reached")
    b.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
