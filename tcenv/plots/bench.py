"""Benchmark figures: gap to the oracle per policy, the bracket per scenario, traces of two policies on one scenario."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.run import RunResult
from tcenv.units import M_S_TO_KMH, RPM_TO_RAD_S


def plot_gap(summary: list[dict[str, Any]], path: Path, title: str) -> Path:
    """Bars of every policy's gap to the oracle (mean time, failures as the time limit)."""
    rows = [r for r in summary if r["gap_to_oracle_pct"] is not None and r["policy"] != "oracle"]
    rows.sort(key=lambda r: r["gap_to_oracle_pct"])
    fig, ax = plt.subplots(figsize=(8, 0.55 * len(rows) + 1.6))
    names = [r["policy"] for r in rows]
    gaps = [r["gap_to_oracle_pct"] for r in rows]
    colours = ["tab:green" if g < 1.0 else "tab:blue" if g < 10 else "tab:red" for g in gaps]
    bars = ax.barh(names, gaps, color=colours)
    for b, r in zip(bars, rows, strict=True):
        label = f"{r['gap_to_oracle_pct']:+.1f} %  ({r['mean_time_s']:.2f} s, {r['failed']} failed)"
        ax.text(b.get_width(), b.get_y() + b.get_height() / 2, "  " + label, va="center", fontsize=8)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel("mean acceleration time, gap to the oracle [%] (failures count as the time limit)")
    ax.set_title(title)
    ax.set_xlim(min(0.0, min(gaps, default=0.0)) - 1, max(gaps, default=1.0) * 1.45 + 1)
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_bracket(bracket: list[dict[str, Any]], times: dict[str, dict[str, float | None]], path: Path,
                 title: str) -> Path:
    """Per scenario, the bracket [lower bound, reference] and every policy's time, relative to the reference.

    ``bracket``: ``{"scenario", "lower_bound_s", "reference_s"}`` per scenario (``BenchmarkResult.bracket``);
    ``times``: per policy, the time of each scenario (None: not reached, not drawn).
    """
    rows = [b for b in bracket if b["reference_s"]]
    fig, ax = plt.subplots(figsize=(11, 0.5 * len(rows) + 2.0))
    markers = "o^sDv<>pPX*h"
    for y, b in enumerate(rows):
        ref = b["reference_s"]
        if b["lower_bound_s"] is not None:
            lb = 100.0 * (b["lower_bound_s"] / ref - 1.0)
            ax.plot([lb, 0.0], [y, y], color="0.75", lw=6, solid_capstyle="butt",
                    label="bracket: lower bound to reference" if y == 0 else None)
            ax.plot([lb], [y], "|", color="k", ms=14)
    for j, (policy, per) in enumerate(t for t in times.items() if t[0] != "reference"):
        xs, ys = [], []
        for y, b in enumerate(rows):
            t = per.get(b["scenario"])
            if t is not None:
                xs.append(100.0 * (t / b["reference_s"] - 1.0))
                ys.append(y)
        ax.plot(xs, ys, markers[j % len(markers)], ms=5, alpha=0.8, label=policy, ls="none")
    ax.axvline(0, color="k", lw=0.8)
    ax.set_yticks(range(len(rows)), [b["scenario"] for b in rows])
    ax.invert_yaxis()
    ax.set_xlabel("time relative to the reference [%] (the bar: from the certified lower bound to the reference)")
    ax.set_title(title)
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_traces(runs: dict[str, RunResult], k: int, scenario: str, path: Path) -> Path:
    """Speed, gear, lock-up engaged fraction and engine speed vs time of the policies on scenario index ``k``.

    Lock-up timing is where policies differ most on climbs (the converter working again after an
    upshift, a last lock-up just below the target), so it has its own panel beside the gear.
    """
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True, gridspec_kw={"height_ratios": [3, 2, 2, 3]})
    styles = ["-", "--", "-.", ":"]
    for j, (name, res) in enumerate(runs.items()):
        t = res.trace["time"][:, k]
        end = int(np.searchsorted(t, res.target_time[k], side="right")) + 1 if res.reached[k] else t.size
        t = t[:end]
        ls = styles[j % len(styles)]
        label = f"{name} ({res.target_time[k]:.2f} s)" if res.reached[k] else f"{name} ({res.end_reason[k]})"
        ax[0].plot(t, res.trace["speed"][:end, k] * M_S_TO_KMH, ls=ls, label=label)
        ax[1].step(t, res.trace["target_gear"][:end, k], where="post", ls=ls, label=name)
        ax[2].plot(t, res.trace["lockup_fraction"][:end, k], ls=ls, label=name)
        ax[3].plot(t, res.trace["engine_speed"][:end, k] / RPM_TO_RAD_S, ls=ls, label=name)
    ax[0].set_ylabel("vehicle speed [km/h]")
    ax[1].set_ylabel("gear [-]")
    ax[1].set_yticks(range(1, N_GEARS + 1))
    ax[2].set_ylabel("lock-up engaged\n(capacity fraction) [-]")
    ax[2].set_ylim(-0.05, 1.05)
    ax[3].set_ylabel("engine speed [rpm]")
    ax[3].set_xlabel("time [s]")
    ax[0].set_title(f"Scenario {scenario}")
    ax[0].legend(fontsize=8, loc="lower right")
    ax[2].legend(fontsize=8, loc="upper left")
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
