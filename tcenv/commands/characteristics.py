"""``tcenv characteristics``: steady-state analysis of a preset, figures (PNG) and numbers (JSON)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from tcenv.analysis.matching import stall_speed
from tcenv.analysis.sensitivity import error_table_markdown, sensitivity, slope_table_markdown
from tcenv.analysis.tractive import full_throttle_matching, shift_speeds, slope_speed, tractive_curves
from tcenv.config import load_preset
from tcenv.units import M_S_TO_KMH, RPM_TO_RAD_S, grade_percent_to_angle

DEFAULT_GRADES = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the options of ``tcenv characteristics`` to ``p``."""
    p.add_argument("--preset", default="paper-14t", help="preset name or TOML path (default: paper-14t)")
    p.add_argument("--out", type=Path, default=Path("out/characteristics"), help="output directory")
    p.add_argument("--soil", default="road", help="soil for slope speeds and shift speeds (default: road)")
    p.add_argument("--grades", type=float, nargs="+", default=list(DEFAULT_GRADES),
                   help="grades in %% for the slope-speed table")


def _clean(x: Any) -> Any:
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, np.ndarray):
        return [_clean(float(v)) for v in x]
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


def run(args: argparse.Namespace) -> int:
    """Run ``tcenv characteristics`` with the parsed ``args`` (see the module docstring); returns the exit status."""
    from tcenv.plots import characteristics as figs

    cfg = load_preset(args.preset)
    d = cfg.build()
    soil = d.soil(args.soil)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)

    eng = d.engine
    w_tmax, m_max = eng.max_torque()
    w_stall = stall_speed(eng, d.converter)
    matching = full_throttle_matching(d, n=160)
    curves = tractive_curves(d, 0.0, soil.rolling_coefficient, n=300)
    shifts = shift_speeds(d, 0.0, soil.rolling_coefficient)
    slopes = []
    for g in args.grades:
        s = slope_speed(d, float(grade_percent_to_angle(g)), soil.rolling_coefficient, soil.adhesion, curves=curves)
        slopes.append({"grade_pct": g, "speed_kmh": s.v * M_S_TO_KMH, "gear": s.gear, "locked": s.locked,
                       "adhesion_limited": s.adhesion_limited})
    sens = sensitivity(d, tuple(args.grades), args.soil)
    sens_curves = {
        "actual": tractive_curves(d, converter=sens.actual, n=300),
        "quadratic": tractive_curves(d, converter=sens.quadratic, n=300),
        "cubic": tractive_curves(d, converter=sens.cubic, n=300),
    }

    files = [
        figs.plot_engine(d, out / "engine.png"),
        figs.plot_matching(d, matching, out / "matching.png"),
        figs.plot_efficiency(sens, out / "fig3_efficiency.png"),
        figs.plot_torque_ratio(sens, out / "fig4_torque_ratio.png"),
        figs.plot_model_errors(sens, out / "fig5_model_errors.png"),
        figs.plot_absorption(sens, out / "fig6_absorption.png"),
        figs.plot_tractive(d, curves, out / "fig7_tractive.png"),
        figs.plot_slope_speed(d, sens, sens_curves, soil.rolling_coefficient, out / "fig8_slope_speed.png"),
        figs.plot_shift_speeds(d, curves, shifts, sens.lockup_kmh, out / "fig9_shift_speeds.png"),
    ]

    result = {
        "preset": cfg.name,
        "soil": args.soil,
        "engine": {
            "rated_power_kw": eng.p_max / 1e3,
            "rated_speed_rpm": eng.omega_rated / RPM_TO_RAD_S,
            "max_torque_nm": m_max,
            "max_torque_speed_rpm": w_tmax / RPM_TO_RAD_S,
            "high_idle_rpm": eng.omega_high_idle / RPM_TO_RAD_S,
        },
        "converter": {
            "model": repr(d.converter),
            "stall_torque_ratio": d.converter.stall_torque_ratio,
            "stall_absorption": d.converter.stall_absorption,
            "full_throttle_stall_speed_rpm": w_stall / RPM_TO_RAD_S,
            "stall_speed_over_rated": w_stall / eng.omega_rated,
        },
        "matching": {
            "turbine_speed_rpm": matching.omega_t / RPM_TO_RAD_S,
            "engine_speed_rpm": matching.omega_p / RPM_TO_RAD_S,
            "engine_torque_nm": matching.m_p,
            "turbine_torque_nm": matching.m_t,
            "efficiency": matching.efficiency,
            "input_power_kw": matching.p_in / 1e3,
        },
        "shift_speeds_kmh": {
            "lockup_gear1": None if shifts.lockup_v is None else shifts.lockup_v * M_S_TO_KMH,
            "upshift": [v * M_S_TO_KMH for v in shifts.upshift_v],
            "upshift_at_range_end": list(shifts.upshift_at_range_end),
        },
        "top_speed_kmh": slope_speed(d, 0.0, soil.rolling_coefficient, curves=curves).v * M_S_TO_KMH,
        "slope_speeds": slopes,
        "sensitivity": {
            "actual": sens.actual.name,
            "minimal_data": {"eta1": sens.eta1, "i1": sens.i1, "kh0": sens.kh0, "k0": sens.k0},
            "speed_ratio": sens.errors_cubic.i,
            "efficiency_error_abs": {"quadratic": sens.errors_quadratic.efficiency_abs,
                                     "cubic": sens.errors_cubic.efficiency_abs},
            "torque_ratio_error_rel": {"quadratic": sens.errors_quadratic.torque_ratio_rel,
                                       "cubic": sens.errors_cubic.torque_ratio_rel},
            "absorption_error_rel": {"quadratic": sens.errors_quadratic.absorption_rel,
                                     "cubic": sens.errors_cubic.absorption_rel},
            "slope_speeds_kmh": [r.__dict__ for r in sens.slope],
            "lockup_speed_kmh": sens.lockup_kmh,
        },
        "figures": [f.name for f in files],
    }
    (out / "characteristics.json").write_text(json.dumps(_clean(result), indent=2))

    print(f"# Characteristics of preset {cfg.name!r} ({args.soil})\n")
    print(f"Engine {eng!r}; max torque {m_max:.0f} N*m at {w_tmax / RPM_TO_RAD_S:.0f} rpm")
    print(f"Converter {d.converter!r}; full-throttle stall at {w_stall / RPM_TO_RAD_S:.0f} rpm "
          f"({w_stall / eng.omega_rated:.3f} x rated)")
    lock = "none" if shifts.lockup_v is None else f"{shifts.lockup_v * M_S_TO_KMH:.1f} km/h"
    print(f"Lock-up speed (gear 1): {lock}; upshift speeds [km/h]: "
          + ", ".join(f"{g}-{g + 1}: {v * M_S_TO_KMH:.1f}" for g, v in enumerate(shifts.upshift_v, start=1)))
    print(f"Top speed on level {args.soil}: {result['top_speed_kmh']:.1f} km/h\n")
    print("## Minimal-data models against the measured converter (paper Figs. 3-6)\n")
    print(error_table_markdown(sens))
    print("\n## Speed on slopes with the measured converter and the models (paper Fig. 8; paper: 0.52 km/h, 5.1 %)\n")
    print(slope_table_markdown(sens))
    print("\nLock-up speed [km/h] with each converter: "
          + ", ".join(f"{k} {v:.2f}" for k, v in sens.lockup_kmh.items() if v is not None))
    print(f"\nWrote {len(files)} figures and characteristics.json to {out}")
    return 0
