"""Time traces of an acceleration run, drawn headless with matplotlib."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.run import RunResult
from tcenv.units import M_S_TO_KMH, RPM_TO_RAD_S


def plot_run(res: RunResult, path: Path, k: int = 0, title: str = "") -> Path:
    """Speed, engine/turbine speed, gear and lock-up, tractive force vs time of vehicle ``k``."""
    tr = res.trace
    t = tr["time"][:, k]
    end = int(np.searchsorted(t, res.target_time[k], side="right")) + 1 if res.reached[k] else t.size
    t = t[:end]

    def col(name: str) -> np.ndarray:
        return tr[name][:end, k]

    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True, gridspec_kw={"height_ratios": [3, 3, 2, 2]})
    ax[0].plot(t, col("speed") * M_S_TO_KMH, "k", lw=1.6)
    for v, tm in res.milestone_times.items():
        if np.isfinite(tm[k]):
            ax[0].plot([tm[k]], [v], "o", color="tab:red", ms=4)
            ax[0].annotate(f"0-{v:.0f}: {tm[k]:.1f} s", (tm[k], v), xytext=(6, -12), textcoords="offset points",
                           fontsize=8, color="tab:red")
    ax[0].set_ylabel("vehicle speed [km/h]")
    ax[1].plot(t, col("engine_speed") / RPM_TO_RAD_S, color="tab:blue", label="engine (impeller)")
    ax[1].plot(t, col("turbine_speed") / RPM_TO_RAD_S, color="tab:orange", ls="--", label="turbine (gearbox input)")
    ax[1].set_ylabel("speed [rpm]")
    ax[1].legend(fontsize=8, loc="lower right")
    ax[2].step(t, col("target_gear"), where="post", color="tab:green", label="gear (target during a shift)")
    ax[2].set_ylabel("gear [-]")
    ax[2].set_yticks(range(1, N_GEARS + 1))
    ax2 = ax[2].twinx()
    ax2.plot(t, col("lockup_fraction"), color="tab:purple", lw=1.0, label="lock-up capacity fraction")
    ax2.fill_between(t, 0, col("lockup_stuck").astype(float) * 0.15, color="tab:purple", alpha=0.25, step="post",
                     label="lock-up stuck")
    ax2.set_ylim(-0.05, 1.3)
    ax2.set_ylabel("lock-up [-]", color="tab:purple")
    h1, l1 = ax[2].get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax[2].legend(h1 + h2, l1 + l2, fontsize=7, loc="upper left")
    ax[3].plot(t, col("tractive_force") / 1e3, color="tab:brown")
    ax[3].set_ylabel("tractive force [kN]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
    ttt = res.target_time[k]
    reached = f"target {res.scenarios[k].target_speed_kmh:.0f} km/h in {ttt:.2f} s" if np.isfinite(ttt) else \
        f"ended: {res.end_reason[k]}"
    ax[0].set_title(f"{title} — {reached}" if title else reached)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
