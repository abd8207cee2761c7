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
            # the discordant pairs: only the first (a) or only the second (b) got home
            "a_only_safe": sum(by[(s, a)].safe and not by[(s, b)].safe for s in chosen),
            "b_only_safe": sum(by[(s, b)].safe and not by[(s, a)].safe for s in chosen),
        })
    return rows


def failure_kind(r: FlightResult) -> str:
    """A failed or unsafe flight's cause in a word: cutoff, collision, elsewhere, unfinished."""
    if r.safe:
        return ""
    if "collision" in r.reason:
        return "collision"
    if "cut-off" in r.reason:
        return "cutoff"
    return "elsewhere" if r.result == "landed_elsewhere" else r.result


def failure_rows(results: Sequence[FlightResult]) -> list[dict[str, object]]:
    """Per policy: how many flights did not get home safely, by cause."""
    rows = []
    for policy in dict.fromkeys(r.policy.value for r in results):
        kinds = [failure_kind(r) for r in results if r.policy.value == policy]
        causes = sorted({k for k in kinds if k})
        rows.append({"policy": policy, "flights": len(kinds),
                     "unsafe": sum(1 for k in kinds if k),
                     **{c: kinds.count(c) for c in causes}})
    return rows


def _f(row: dict[str, object], key: str) -> float:
    value = row[key]
    assert isinstance(value, (int, float)), (key, value)
    return float(value)


def _ci(row: dict[str, object], key: str, digits: int, sign: str = "") -> str:
    """``row[key]`` with its ``_low``/``_high`` bounds (summary and paired rows alike)."""
    stem = key.removesuffix("_rate").removesuffix("_mean")
    v, lo, hi = _f(row, key), _f(row, f"{stem}_low"), _f(row, f"{stem}_high")
    return f"{v:{sign}.{digits}f} [{lo:{sign}.{digits}f}, {hi:{sign}.{digits}f}]"


def fault_table(summary: Sequence[dict[str, object]], pairs: Sequence[dict[str, object]],
                a: str = "replan", b: str = "rtl") -> str:
    """Markdown, one row per fault kind: each policy's safe-return rate (95 % Wilson) and mean
    reward (95 % t), and ``a`` minus ``b`` on the same draws (95 % t of the pairs)."""
    policies = list(dict.fromkeys(str(r["policy"]) for r in summary))
    kinds = list(dict.fromkeys(str(r["fault_kind"]) for r in summary))
    cell = {(str(r["policy"]), str(r["fault_kind"])): r for r in summary}
    pair = {str(r["fault_kind"]): r for r in pairs if r["compare"] == f"{a}-{b}"}
    head = ["fault", "n", *(f"{p} safe" for p in policies), *(f"{p} reward" for p in policies)]
    if pair:
        head += [f"{a} - {b} reward", f"{a} - {b} safe", f"only {a} / only {b} safe"]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for kind in kinds:
        got = [cell.get((p, kind)) for p in policies]
        n = max(int(_f(g, "flights")) for g in got if g is not None)
        row = [kind.replace("_", " "), str(n)]
        row += [_ci(g, "safe_rate", 3) if g else "" for g in got]
        row += [_ci(g, "reward_mean", 1) if g else "" for g in got]
        if pair:
            d = pair.get(kind)
            row += ["", "", ""] if d is None else [
                _ci(d, "reward_diff", 1, "+"), _ci(d, "safe_diff", 3, "+"),
                f"{d['a_only_safe']} / {d['b_only_safe']}"]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)
