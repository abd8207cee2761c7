"""Per-flight rows (CSV; pyarrow is not installed here, so no Parquet) and the summary with
confidence intervals: Wilson for rates, Student's t for means and for paired differences.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from campaigns.cosim import FlightResult

Z95 = 1.959963984540054
ALL = "all"


def flight_row(r: FlightResult) -> dict[str, object]:
    d = r.draw
    return {
        "seed": d.seed, "policy": r.policy.value, "fault_kind": d.fault_kind,
        "trajectory": d.trajectory, "direction": d.direction, "past_flights": d.past_flights,
        "wind_force_n": round(d.wind_force_n, 4), "wind_from_deg": round(d.wind_from_deg, 2),
        "fault_onset_s": round(d.fault_onset_s, 2), "fault_magnitude": round(d.fault_magnitude, 4),
        "detected": r.detected, "detected_s": _num(r.detected_s),
        "decisions": ";".join(f"{x.time_s:.1f}:{x.action}:{x.reason}" for x in r.decisions),
        "first_decision_s": _num(r.decisions[0].time_s if r.decisions else math.nan),
        "replans": r.replans, "plan_reward": _num(r.plan_reward),
        "plan_waypoints": " ".join(r.plan_waypoints),
        "result": r.result, "safe": int(r.safe), "reason": r.reason,
        "flight_time_s": round(r.flight_time_s, 2), "margin_s": round(r.margin_s, 2),
        "reward": r.reward, "original_reward": r.original_reward,
        "waypoints": " ".join(r.waypoints),
        "physics_s": round(r.timing.physics_s, 4), "estimation_s": round(r.timing.estimation_s, 4),
        "planning_s": round(r.timing.planning_s, 4), "other_s": round(r.timing.other_s, 4),
    }


def _num(v: float) -> float | str:
    return "" if not math.isfinite(v) else round(v, 3)


def write_csv(path: Path, rows: Sequence[dict[str, object]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as fh:
        if not rows:
            return
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


@dataclass(frozen=True, slots=True, kw_only=True)
class Interval:
    value: float
    low: float
    high: float


def wilson(successes: int, n: int, z: float = Z95) -> Interval:
    if n == 0:
        return Interval(value=math.nan, low=math.nan, high=math.nan)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return Interval(value=p, low=max(centre - half, 0.0), high=min(centre + half, 1.0))


def t_mean(values: Iterable[float], level: float = 0.95) -> Interval:
    x = np.asarray(list(values), dtype=np.float64)
    if len(x) == 0:
        return Interval(value=math.nan, low=math.nan, high=math.nan)
    mean = float(x.mean())
    if len(x) < 2:
        return Interval(value=mean, low=math.nan, high=math.nan)
    half = float(stats.t.ppf(0.5 + level / 2, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x)))
    return Interval(value=mean, low=mean - half, high=mean + half)


def summary_rows(results: Sequence[FlightResult]) -> list[dict[str, object]]:
    """One row per policy x fault kind (and ``all``): safe-return rate, reward, margin."""
    rows = []
    for policy in dict.fromkeys(r.policy.value for r in results):
        mine = [r for r in results if r.policy.value == policy]
        for kind in [ALL, *sorted({r.draw.fault_kind for r in mine})]:
            group = [r for r in mine if kind == ALL or r.draw.fault_kind == kind]
            safe = wilson(sum(r.safe for r in group), len(group))
            reward = t_mean(r.reward for r in group)
            margins = np.array([r.margin_s for r in group])
            rows.append({
                "policy": policy, "fault_kind": kind, "flights": len(group),
                "safe": sum(r.safe for r in group), "safe_rate": round(safe.value, 4),
                "safe_low": round(safe.low, 4), "safe_high": round(safe.high, 4),
                "reward_mean": round(reward.value, 3), "reward_low": round(reward.low, 3),
                "reward_high": round(reward.high, 3),
                "margin_s_median": round(float(np.median(margins)), 1),
                "margin_s_p10": round(float(np.percentile(margins, 10)), 1),
                "replans_mean": round(float(np.mean([r.replans for r in group])), 3),
            })
    return rows


def paired_rows(results: Sequence[FlightResult], a: str, b: str) -> list[dict[str, object]]:
    """``a`` minus ``b`` on the same draws: reward and safe return, t intervals of the pairs."""
    by = {(r.draw.seed, r.policy.value): r for r in results}
    seeds = sorted({s for s, p in by if p == a} & {s for s, p in by if p == b})
    rows = []
    for kind in [ALL, *sorted({by[(s, a)].draw.fault_kind for s in seeds})]:
        chosen = [s for s in seeds if kind == ALL or by[(s, a)].draw.fault_kind == kind]
        dr = t_mean(by[(s, a)].reward - by[(s, b)].reward for s in chosen)
        ds = t_mean(float(by[(s, a)].safe) - float(by[(s, b)].safe) for s in chosen)
        rows.append({
            "compare": f"{a}-{b}", "fault_kind": kind, "pairs": len(chosen),
            "reward_diff": round(dr.value, 3), "reward_diff_low": round(dr.low, 3),
            "reward_diff_high": round(dr.high, 3), "safe_diff": round(ds.value, 4),
            "safe_diff_low": round(ds.low, 4), "safe_diff_high": round(ds.high, 4),
        })
    return rows
