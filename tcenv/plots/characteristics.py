"""Figures of the steady-state characteristics (paper Figures 3-9), drawn headless with matplotlib."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from tcenv.analysis.matching import MatchingResult
from tcenv.analysis.sensitivity import SensitivityResult
from tcenv.analysis.tractive import ShiftSpeeds, TractiveCurve
from tcenv.physics import vehicle as veh
from tcenv.physics.converter import CubicConverter
from tcenv.physics.driveline import Driveline
from tcenv.physics.jit import elementwise
from tcenv.units import M_S_TO_KMH, RPM_TO_RAD_S, grade_percent_to_angle

GEAR_COLOURS = [f"C{k}" for k in range(10)]  # matplotlib's default cycle
I_FINE = np.linspace(0.0, 1.0, 501)


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _table_and_models(ax: plt.Axes, res: SensitivityResult, what: str) -> None:
    a, q, c = res.actual, res.quadratic, res.cubic
    fn = {"eta": lambda x: x.efficiency(I_FINE), "kh": lambda x: x.torque_ratio(I_FINE)}[what]
    pts = a.speed_ratio
    ax.plot(I_FINE, fn(a), color="k", lw=2, label="actual (TC_lambda, interpolated)")
    ax.plot(pts, a.efficiency(pts) if what == "eta" else a.torque_ratio(pts), "ko", ms=4, label="actual, table points")
    ax.plot(I_FINE, fn(q), color="tab:blue", ls="--", label="2nd-order model (eq. 13)")
    ax.plot(I_FINE, fn(c), color="tab:red", ls="-.", label="3rd-order model (eq. 14, corrected)")


def plot_efficiency(res: SensitivityResult, path: Path) -> Path:
    """Converter efficiency vs speed ratio, measured and both models (paper Fig. 3), saved to ``path``."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    _table_and_models(ax, res, "eta")
    ax.plot(I_FINE, 0.95 * I_FINE, color="grey", lw=0.8, ls=":", label="coupling line 0.95 i (eq. 12)")
    ax.axvline(res.i1, color="grey", lw=0.6)
    ax.annotate(f"eta1 = {res.eta1:.3f} at i1 = {res.i1:.3f}", (res.i1, res.eta1), xytext=(0.35, 0.95),
                arrowprops={"arrowstyle": "->"})
    ax.set(xlabel="speed ratio i = n_turbine / n_impeller [-]", ylabel="efficiency [-]", xlim=(0, 1),
           ylim=(0, 1.05), title="Converter efficiency: measured vs minimal-data models (paper Fig. 3)")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return _save(fig, path)


def plot_torque_ratio(res: SensitivityResult, path: Path) -> Path:
    """Torque ratio vs speed ratio, measured and both models (paper Fig. 4), saved to ``path``."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    _table_and_models(ax, res, "kh")
    ax.set(xlabel="speed ratio i [-]", ylabel="torque ratio Kh = M_turbine / M_impeller [-]", xlim=(0, 1),
           title="Torque ratio: measured vs models (paper Fig. 4)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    return _save(fig, path)


def plot_model_errors(res: SensitivityResult, path: Path) -> Path:
    """Efficiency and torque-ratio errors of both models vs speed ratio (paper Fig. 5), saved to ``path``."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for err, colour, label in ((res.errors_quadratic, "tab:blue", "2nd order"),
                               (res.errors_cubic, "tab:red", "3rd order")):
        a1.plot(err.i, 100 * err.efficiency_abs, "o-", color=colour, ms=4, label=label)
        a2.plot(err.i, 100 * err.torque_ratio_rel, "o-", color=colour, ms=4, label=label)
    a1.set(xlabel="speed ratio i [-]", ylabel="efficiency error, model - actual [% points]",
           title="Efficiency error (paper Fig. 5)")
    a2.set(xlabel="speed ratio i [-]", ylabel="torque-ratio error, model/actual - 1 [%]",
           title="Torque-ratio error (paper Fig. 5)")
    for a in (a1, a2):
        a.axhline(0, color="k", lw=0.6)
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    return _save(fig, path)


def plot_absorption(res: SensitivityResult, path: Path) -> Path:
    """Absorption K vs speed ratio, measured and eq. (18), with its error (paper Fig. 6), saved to ``path``."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    a = res.actual
    i = np.linspace(0.0, 0.97, 400)
    ax.plot(i, a.absorption(i), "k", lw=2, label="actual (TC_lambda, scaled)")
    ax.plot(a.speed_ratio[:-1], a.table_absorption[:-1], "ko", ms=4)
    normalised = CubicConverter(res.eta1, res.i1, res.kh0, res.k0, "paper_normalised")
    ax.plot(i, res.cubic.absorption(i), "tab:red", ls="--", label="eq. (18) as printed: K0 + e^i/(1-i)")
    ax.plot(i, normalised.absorption(i), "tab:purple", ls=":", label="normalised: K0 - 1 + e^i/(1-i)")
    ax.set(xlabel="speed ratio i [-]", ylabel="absorption K = omega^2 / M_impeller [(rad/s)^2/(N m)]",
           xlim=(0, 1), ylim=(0, 3.5 * res.k0), title="Absorption characteristic (paper Fig. 6)")
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    err = 100 * res.errors_cubic.absorption_rel
    ax2.plot(res.errors_cubic.i, err, "s-", color="tab:orange", ms=3, lw=0.8, label="relative error (as printed)")
    ax2.set_ylabel("relative error of the model [%]", color="tab:orange")
    ax2.axhline(0, color="tab:orange", lw=0.5)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="upper left", fontsize=8)
    return _save(fig, path)


def plot_matching(driveline: Driveline, m: MatchingResult, path: Path) -> Path:
    """Engine full-load torque, impeller load curves and full-throttle matching points, saved to ``path``."""
    eng = driveline.engine
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    w = np.linspace(eng.omega_idle * 0.8, eng.omega_high_idle * 1.02, 300)
    rpm = w / RPM_TO_RAD_S
    ax.plot(rpm, eng.full_load_torque(w), "k", lw=2, label="engine full-load torque M_e")
    conv = driveline.converter
    for i in (0.0, 0.4, 0.6, 0.8, 0.9):
        m_p = w**2 * conv.inverse_absorption(i)
        ax.plot(rpm, m_p, lw=0.9, label=f"impeller load, i = {i:.1f}")
    ok = np.isfinite(m.omega_p)
    ax.plot(m.omega_p[ok] / RPM_TO_RAD_S, m.m_p[ok], "r.", ms=3, label="matching points (full throttle)")
    ax.set(xlabel="engine speed [rpm]", ylabel="torque [N m]", ylim=(0, 1.3 * float(np.nanmax(m.m_p))),
           title="Engine-converter matching at full throttle")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return _save(fig, path)


def plot_tractive(driveline: Driveline, curves: list[TractiveCurve], path: Path) -> Path:
    """Dynamic factor vs speed (km/h) per gear and mode, with the adhesion limits (paper Fig. 7), saved to ``path``."""
    fig, ax = plt.subplots(figsize=(8.5, 5))
    for c in curves:
        col = GEAR_COLOURS[(c.gear - 1) % 10]
        ax.plot(c.v * M_S_TO_KMH, c.dynamic_factor, color=col, ls="-" if c.locked else "--",
                lw=1.4 if c.locked else 1.1,
                label=f"gear {c.gear} {'locked' if c.locked else 'converter'}")
    for name, soil in driveline.soils.items():
        ax.axhline(soil.adhesion, color="grey", ls=":", lw=0.8)
        ax.text(1, soil.adhesion + 0.01, f"adhesion limit, {name}", fontsize=7, color="grey")
    ax.set(xlabel="vehicle speed [km/h]", ylabel="tractive (dynamic) factor D = (F - F_aero) / (m g) [-]",
           xlim=(0, None), ylim=(0, None), title="Tractive characteristics, full throttle (paper Fig. 7)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper right")
    return _save(fig, path)


def plot_slope_speed(driveline: Driveline, res: SensitivityResult, curves: dict[str, list[TractiveCurve]],
                     f_roll: float, path: Path) -> Path:
    """Gears 1-2 converter force vs road load on the grades, measured and models (paper Fig. 8), saved to ``path``."""
    b = driveline.body
    fig, ax = plt.subplots(figsize=(8, 5))
    styles = {"actual": ("k", "-"), "quadratic": ("tab:blue", "--"), "cubic": ("tab:red", "-.")}
    for name, cs in curves.items():
        col, ls = styles[name]
        for c in cs:
            if not c.locked and c.gear <= 2:
                ax.plot(c.v * M_S_TO_KMH, c.force / 1e3, color=col, ls=ls, label=f"{name} converter, gears 1-2")
    v = np.linspace(0, 30, 200) / M_S_TO_KMH
    for row in res.slope:
        if row.locked or row.gear > 2:
            continue
        alpha = float(grade_percent_to_angle(row.grade_pct))
        def load(x: float, a: float = alpha) -> float:
            return float(veh.road_load(x, f_roll, b.mass, b.gravity, a, b.air_density, b.drag_area))

        r = elementwise(load, v)
        ax.plot(v * M_S_TO_KMH, r / 1e3, color="grey", lw=0.8)
        ax.text(29.8, r[-1] / 1e3, f"{row.grade_pct:.0f} %", fontsize=7, color="grey", va="bottom", ha="right")
        ax.plot([row.actual_kmh], [float(np.interp(row.actual_kmh / M_S_TO_KMH, v, r)) / 1e3], "ko", ms=4)
    ax.set(xlabel="vehicle speed [km/h]", ylabel="force [kN]", xlim=(0, 30), ylim=(0, None),
           title="Speed on slopes: converter model vs measured (paper Fig. 8)")
    ax.grid(alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles, strict=False))
    ax.legend(uniq.values(), uniq.keys(), fontsize=7, loc="upper right")
    return _save(fig, path)


def plot_shift_speeds(driveline: Driveline, curves: list[TractiveCurve], shifts: ShiftSpeeds,
                      lockup_kmh: dict[str, float | None], path: Path) -> Path:
    """Level-road acceleration per gear with the lock-up and upshift speeds (paper Fig. 9), saved to ``path``."""
    fig, ax = plt.subplots(figsize=(8.5, 5))
    for c in curves:
        if not c.locked and c.gear > 1:
            continue
        col = GEAR_COLOURS[(c.gear - 1) % 10]
        ok = c.acceleration > -0.5
        ax.plot(c.v[ok] * M_S_TO_KMH, c.acceleration[ok], color=col, ls="-" if c.locked else "--",
                label=f"gear {c.gear} {'locked' if c.locked else 'converter'}")
    if shifts.lockup_v is not None:
        ax.axvline(shifts.lockup_v * M_S_TO_KMH, color="k", ls=":", lw=0.9)
        ax.text(shifts.lockup_v * M_S_TO_KMH, ax.get_ylim()[1] * 0.75, f" lock-up {shifts.lockup_v * M_S_TO_KMH:.1f}",
                fontsize=7)
    for g, v in enumerate(shifts.upshift_v, start=1):
        ax.axvline(v * M_S_TO_KMH, color="grey", ls=":", lw=0.8)
        ax.text(v * M_S_TO_KMH, ax.get_ylim()[1] * (0.68 - 0.06 * (g % 2)), f" {g}-{g + 1}: {v * M_S_TO_KMH:.1f}",
                fontsize=7)
    lock_txt = ", ".join(f"{k} {v:.1f}" for k, v in lockup_kmh.items() if v is not None)
    ax.set(xlabel="vehicle speed [km/h]", ylabel="acceleration on level road [m/s^2]", ylim=(0, None),
           title="Shift speeds from the characteristics (paper Fig. 9)")
    ax.text(0.5, 0.97, f"lock-up speed with measured / model converters [km/h]: {lock_txt}",
            transform=ax.transAxes, ha="center", va="top", fontsize=7,
            bbox={"facecolor": "white", "edgecolor": "grey", "alpha": 0.9})
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="center right")
    return _save(fig, path)


def plot_engine(driveline: Driveline, path: Path) -> Path:
    """Engine full-load torque, friction torque and full-load power vs speed (rpm), saved to ``path``."""
    eng = driveline.engine
    w = np.linspace(eng.omega_stall, eng.omega_high_idle * 1.03, 300)
    rpm = w / RPM_TO_RAD_S
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    ax.plot(rpm, eng.full_load_torque(w), "k", lw=2, label="full-load torque [N m]")
    ax.plot(rpm, -eng.friction_torque(w), "tab:gray", label="closed throttle (friction) [N m]")
    ax.set(xlabel="engine speed [rpm]", ylabel="torque [N m]", title=f"Engine: {eng!r}")
    ax2 = ax.twinx()
    ax2.plot(rpm, eng.full_load_power(w) / 1e3, "tab:red", label="full-load power [kW]")
    ax2.set_ylabel("power [kW]", color="tab:red")
    ax.grid(alpha=0.3)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="lower center")
    return _save(fig, path)

