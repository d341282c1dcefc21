"""The paper's sensitivity study on independent data (its Figures 3-6 and 8, 9).

A measured heavy-vehicle converter (``data/tc_vehicleinterfaces_lambda.csv``, VehicleInterfaces
TC_lambda) stands in as the "actual" converter. Scaled in size so that it stalls the preset's engine
at the same speed as the preset's own converter, it is fitted by the 2nd- and 3rd-order
minimal-data models; the study reports their characteristic errors and how far they move the
speed reachable on a slope and the lock-up speed.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from tcenv.analysis.matching import stall_speed
from tcenv.analysis.tractive import shift_speeds, slope_speed, tractive_curves
from tcenv.paths import DATA_DIR
from tcenv.physics.converter import Converter, TabulatedConverter
from tcenv.physics.converter_fit import ModelErrors, fit_models, minimal_data, model_errors
from tcenv.physics.driveline import Driveline
from tcenv.units import M_S_TO_KMH, grade_percent_to_angle

#: The reference table and the parameters its source gives (file header).
LAMBDA_TABLE = DATA_DIR / "tc_vehicleinterfaces_lambda.csv"
LAMBDA_DIAMETER_M = 0.43
LAMBDA_DENSITY_KG_M3 = 860.0
LAMBDA_GRAVITY_M_S2 = 9.8


def lambda_reference_converter() -> TabulatedConverter:
    """The VehicleInterfaces TC_lambda converter as published (D = 0.43 m, oil 860 kg/m^3)."""
    return TabulatedConverter.from_csv(LAMBDA_TABLE, diameter_m=LAMBDA_DIAMETER_M,
                                       density_kg_m3=LAMBDA_DENSITY_KG_M3, gravity_m_s2=LAMBDA_GRAVITY_M_S2,
                                       name="TC_lambda (measured)")


def scaled_to_engine(table: TabulatedConverter, driveline: Driveline) -> TabulatedConverter:
    """``table`` resized (K scaled, K ~ D^-5) to the preset's stall speed.

    The resized table stalls the preset's engine where the preset's converter does at full throttle.
    """
    target = stall_speed(driveline.engine, driveline.converter)
    m_e = float(driveline.engine.full_load_torque(target))
    factor = target**2 / m_e / table.stall_absorption
    return table.scaled(factor, f"{table.name}, scaled x{factor:.3g}")


@dataclasses.dataclass(frozen=True)
class SlopeRow:
    """Slope speeds (km/h) at one grade (%) with the actual converter and both models."""

    grade_pct: float
    actual_kmh: float
    quadratic_kmh: float
    cubic_kmh: float
    gear: int
    locked: bool


@dataclasses.dataclass(frozen=True)
class SensitivityResult:
    """Outcome of ``sensitivity``.

    Attributes:
        actual: the measured converter, scaled to the preset's engine.
        quadratic, cubic: the 2nd- and 3rd-order models fitted to its minimal data.
        eta1, i1, kh0, k0: the minimal data read off the table (SI).
        errors_quadratic, errors_cubic: the models' characteristic errors against it.
        slope: the slope speeds per grade.
        lockup_kmh: 1st-gear lock-up speed (km/h, None where there is none) with each converter, by name.
    """

    actual: TabulatedConverter
    quadratic: Converter
    cubic: Converter
    eta1: float
    i1: float
    kh0: float
    k0: float
    errors_quadratic: ModelErrors
    errors_cubic: ModelErrors
    slope: tuple[SlopeRow, ...]
    lockup_kmh: dict[str, float | None]


def sensitivity(driveline: Driveline, grades_pct: tuple[float, ...] = (5, 10, 15, 20, 25, 30, 35, 40, 45, 50),
                soil: str = "road", absorption: str = "paper") -> SensitivityResult:
    """Run the study for ``driveline`` on ``soil`` over ``grades_pct``."""
    actual = scaled_to_engine(lambda_reference_converter(), driveline)
    md = minimal_data(actual)
    quad, cubic = fit_models(actual, absorption)
    i_pts = actual.speed_ratio
    s = driveline.soil(soil)
    convs = {"actual": actual, "quadratic": quad, "cubic": cubic}
    curves = {name: tractive_curves(driveline, converter=c, n=400) for name, c in convs.items()}
    rows = []
    for g in grades_pct:
        alpha = float(grade_percent_to_angle(g))
        res = {name: slope_speed(driveline, alpha, s.rolling_coefficient, curves=curves[name]) for name in convs}
        rows.append(SlopeRow(float(g), res["actual"].v * M_S_TO_KMH, res["quadratic"].v * M_S_TO_KMH,
                             res["cubic"].v * M_S_TO_KMH, res["actual"].gear, res["actual"].locked))
    lock = {}
    for name, c in convs.items():
        v = shift_speeds(driveline, 0.0, s.rolling_coefficient, converter=c).lockup_v
        lock[name] = None if v is None else v * M_S_TO_KMH
    return SensitivityResult(actual, quad, cubic, md.eta1, md.i1, md.kh0, md.k0,
                             model_errors(quad, actual, i_pts), model_errors(cubic, actual, i_pts),
                             tuple(rows), lock)


def error_table_markdown(res: SensitivityResult) -> str:
    """The per-speed-ratio error table (Figures 3-6) as Markdown."""
    lines = [
        f"Minimal data read off the table: eta1 = {res.eta1:.4f} at i1 = {res.i1:.4f}, "
        f"Kh0 = {res.kh0:.3f}, K0 = {res.k0:.3f} (rad/s)^2/(N*m)",
        "",
        "| i | eta table | eta err 2nd (pts) | eta err 3rd (pts) | Kh table | Kh err 2nd % | Kh err 3rd % "
        "| K table | K err 2nd % | K err 3rd % |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    eq, ec = res.errors_quadratic, res.errors_cubic
    eta_t = res.actual.efficiency(eq.i)
    kh_t = res.actual.torque_ratio(eq.i)
    k_t = res.actual.absorption(eq.i)
    for k, i in enumerate(eq.i):
        lines.append(
            f"| {i:.2f} | {eta_t[k]:.3f} | {100 * eq.efficiency_abs[k]:+.1f} | {100 * ec.efficiency_abs[k]:+.1f} "
            f"| {kh_t[k]:.3f} | {_pct(eq.torque_ratio_rel[k])} | {_pct(ec.torque_ratio_rel[k])} "
            f"| {k_t[k]:.1f} | {_pct(eq.absorption_rel[k])} | {_pct(ec.absorption_rel[k])} |"
        )
    return "\n".join(lines)


def slope_table_markdown(res: SensitivityResult) -> str:
    """Slope speeds with the actual converter and both models, and the errors (Figure 8)."""
    lines = [
        "| grade % | gear (mode) | actual km/h | 2nd order km/h | err km/h (%) | 3rd order km/h | err km/h (%) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in res.slope:
        mode = "locked" if r.locked else "converter"
        lines.append(
            f"| {r.grade_pct:.0f} | {r.gear} ({mode}) | {r.actual_kmh:.2f} | {r.quadratic_kmh:.2f} | "
            f"{_err(r.quadratic_kmh, r.actual_kmh)} | {r.cubic_kmh:.2f} | {_err(r.cubic_kmh, r.actual_kmh)} |"
        )
    return "\n".join(lines)


def _pct(x: float) -> str:
    return "n/a" if not np.isfinite(x) else f"{100 * x:+.1f}"


def _err(model: float, actual: float) -> str:
    d = model - actual
    rel = f"{100 * d / actual:+.1f}" if actual > 0 else "n/a"
    return f"{d:+.2f} ({rel})"
