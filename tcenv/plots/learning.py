"""Learning curve of a PPO run: evaluation acceleration time vs timesteps, with reference lines."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def plot_learning_curve(timesteps: np.ndarray, mean_time_s: np.ndarray, references: dict[str, float],
                        path: Path, title: str) -> Path:
    """Mean evaluation time (s) vs timesteps with the reference times as lines, saved to ``path``."""
    fig, ax = plt.subplots(figsize=(8, 4.8))
    steps = np.asarray(timesteps, dtype=float)
    ax.plot(steps / 1e6, mean_time_s, "o-", ms=3, color="tab:purple", label="PPO (deterministic)")
    if steps.size and steps[0] == 0.0:
        ax.plot([0.0], [mean_time_s[0]], "s", ms=7, mfc="none", color="tab:purple",
                label=f"warm start (before PPO): {mean_time_s[0]:.2f} s")
    colours = ["k", "tab:green", "tab:orange", "tab:blue", "tab:red"]
    for (name, value), c in zip(sorted(references.items(), key=lambda kv: kv[1]), colours, strict=False):
        ax.axhline(value, color=c, ls="--", lw=1.0, label=f"{name}: {value:.2f} s")
    if "oracle" in references:
        o = references["oracle"]
        ax.axhspan(o, 1.01 * o, color="k", alpha=0.08, lw=0, label="within 1 % of the oracle")
    ax.set_xlabel("timesteps [millions]")
    ax.set_ylabel("mean acceleration time on the evaluation suite [s]\n(failures count as the time limit)")
    ax.set_title(title)
    lo = min([*references.values(), float(np.min(mean_time_s))]) if len(mean_time_s) else 0
    ax.set_ylim(lo * 0.97, min(float(np.max(mean_time_s)) if len(mean_time_s) else 60, 2.0 * lo) * 1.03)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
