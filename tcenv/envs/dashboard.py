"""A dashboard frame (speed, rpm, gear, lock-up, tractive force) drawn headless for ``render()``."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from tcenv.config.scenario import Scenario
from tcenv.units import RPM_TO_RAD_S


def render_dashboard(info: dict[str, Any], scenario: Scenario, omega_rated: float,
                     size_px: tuple[int, int] = (640, 360)) -> np.ndarray:
    """An RGB frame ``(height, width, 3)`` uint8 of the vehicle's state."""
    w, h = size_px
    fig = Figure(figsize=(w / 80, h / 80), dpi=80)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(0, 16)
    ax.set_ylim(0, 9)
    ax.axis("off")
    speed = float(info["speed_kmh"])
    rpm = float(info["engine_rpm"])
    rated_rpm = omega_rated / RPM_TO_RAD_S
    bars = (
        ("speed", speed, max(scenario.target_speed_kmh * 1.25, 10.0), f"{speed:5.1f} km/h", "tab:blue",
         scenario.target_speed_kmh),
        ("engine", rpm, rated_rpm * 1.25, f"{rpm:5.0f} rpm", "tab:red", rated_rpm),
        ("turbine", float(info["turbine_rpm"]), rated_rpm * 1.25, f"{float(info['turbine_rpm']):5.0f} rpm",
         "tab:orange", None),
        ("tractive", float(info["tractive_force_n"]) / 1e3, 100.0, f"{float(info['tractive_force_n']) / 1e3:5.1f} kN",
         "tab:brown", None),
    )
    for row, (label, value, full, text, colour, mark) in enumerate(bars):
        y = 7.6 - 1.5 * row
        ax.add_patch(matplotlib.patches.Rectangle((3.0, y), 8.0, 0.8, color="0.9"))
        frac = min(max(value / full, 0.0), 1.0)
        ax.add_patch(matplotlib.patches.Rectangle((3.0, y), 8.0 * frac, 0.8, color=colour))
        if mark is not None:
            ax.plot([3.0 + 8.0 * mark / full] * 2, [y - 0.1, y + 0.9], color="k", lw=2)
        ax.text(0.3, y + 0.4, label, va="center", fontsize=12)
        ax.text(11.3, y + 0.4, text, va="center", fontsize=12, family="monospace")
    gear = int(info["gear"])
    ax.text(13.0, 6.2, str(gear), fontsize=54, ha="center", va="center", weight="bold",
            color="tab:green" if not info["shifting"] else "tab:olive")
    ax.text(13.0, 8.3, "gear" + (" (shifting)" if info["shifting"] else ""), fontsize=10, ha="center")
    lu = float(info["lockup_fraction"])
    ax.add_patch(matplotlib.patches.Circle((13.0, 3.3), 0.6, color=(0.5, 0.2, 0.7, 0.2 + 0.8 * lu)))
    ax.text(13.0, 2.3, f"lock-up {lu:.0%}", fontsize=10, ha="center")
    ax.text(0.3, 0.6, f"{scenario.name}: grade {scenario.grade_pct:.0f} %, {scenario.soil}, "
                      f"t = {float(info['time_s']):5.1f} s, throttle {float(info['throttle']):.0%}, "
                      f"fuel {float(info['fuel_kg']) * 1e3:5.0f} g", fontsize=10)
    canvas.draw()
    frame = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
    return frame
