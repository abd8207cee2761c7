"""Campaign figures: safe-return rate and reward by policy and fault kind, margin distribution."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from campaigns.cosim import FlightResult  # noqa: E402
from campaigns.results import ALL, summary_rows  # noqa: E402


def plot_campaign(results: Sequence[FlightResult], out_dir: Path) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = summary_rows(results)
    policies = list(dict.fromkeys(str(r["policy"]) for r in rows))
    kinds = [ALL, *sorted({str(r["fault_kind"]) for r in rows} - {ALL})]
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5))
    width = 0.8 / max(len(policies), 1)
    x = np.arange(len(kinds))
    for k, policy in enumerate(policies):
        got = {str(r["fault_kind"]): r for r in rows if r["policy"] == policy}
        for ax, key in zip(axes, ("safe", "reward"), strict=True):
            mid = np.array([float(got[c][f"{key}_rate" if key == "safe" else "reward_mean"])
                            if c in got else np.nan for c in kinds])
            low = np.array([float(got[c][f"{key}_low"]) if c in got else np.nan for c in kinds])
            high = np.array([float(got[c][f"{key}_high"]) if c in got else np.nan for c in kinds])
            ax.bar(x + (k - (len(policies) - 1) / 2) * width, mid, width, label=policy,
                   yerr=np.vstack([mid - low, high - mid]), capsize=3)
    axes[0].set_ylabel("safe-return rate (95 % Wilson)")
    axes[1].set_ylabel("reward of waypoints reached (95 % t)")
    for ax in axes:
        ax.set_xticks(x, kinds, rotation=25, ha="right")
        ax.legend()
    fig.tight_layout()
    bars = out_dir / "safe_and_reward.png"
    fig.savefig(bars, dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for policy in policies:
        margins = [r.margin_s for r in results if r.policy.value == policy]
        ax.hist(margins, bins=40, alpha=0.5, label=policy)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xlabel("margin at the end (s of hover left; < 0: flight home owed at failure)")
    ax.set_ylabel("flights")
    ax.legend()
    fig.tight_layout()
    hist = out_dir / "margin.png"
    fig.savefig(hist, dpi=120)
    plt.close(fig)
    return [bars, hist]
