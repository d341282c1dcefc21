"""Engine-converter matching at steady state (the paper's section 3; its reference (1)).

For each turbine speed the impeller runs where the engine torque equals the impeller torque
``M_e(omega_p) = omega_p^2 / K(i)``, ``i = omega_t/omega_p``. The turbine then delivers
``M_t = Kh(i) * M_p``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from tcenv.physics import converter_formulas as cf
from tcenv.physics import engine as eng
from tcenv.physics.converter import Converter
from tcenv.physics.engine import DieselEngine


@dataclasses.dataclass(frozen=True)
class MatchingResult:
    """Steady operating points, one per turbine speed (SI; NaN where no match exists).

    Attributes: omega_t, omega_p (rad/s), m_p (engine = impeller torque, N*m), m_t (turbine
    torque, N*m), speed_ratio, torque_ratio, efficiency, p_in, p_out (W).
    """

    omega_t: np.ndarray
    omega_p: np.ndarray
    m_p: np.ndarray
    m_t: np.ndarray
    speed_ratio: np.ndarray
    torque_ratio: np.ndarray
    efficiency: np.ndarray
    p_in: np.ndarray
    p_out: np.ndarray


def engine_net_torque(engine: DieselEngine, omega: float, throttle: float) -> float:
    """Net engine torque (N*m) at one speed (rad/s) and throttle."""
    return float(eng.engine_torques(omega, throttle, *engine.params)[0])


def match_point(engine: DieselEngine, converter: Converter, omega_t: float, throttle: float = 1.0) -> float:
    """Impeller (= engine) speed in rad/s at which engine and impeller torques balance; NaN if none.

    Solved by Brent's method between ``omega_p = omega_t`` (i = 1, no impeller torque) and the
    speed where the engine torque has fallen to zero on its governor line.
    """
    p = converter.params

    def residual(omega_p: float) -> float:
        m_p, _ = cf.converter_torques(omega_p, omega_t, *p)
        return engine_net_torque(engine, omega_p, throttle) - m_p

    lo = max(omega_t, 0.0) + 1e-9
    hi = _engine_zero_torque_speed(engine, throttle)
    if hi <= lo or residual(lo) <= 0.0:
        return float("nan")
    return float(brentq(residual, lo, hi, xtol=1e-12, rtol=1e-13, maxiter=200))


def _engine_zero_torque_speed(engine: DieselEngine, throttle: float) -> float:
    """A speed above which the engine torque at ``throttle`` is negative (end of the governor line)."""
    w = engine.omega_high_idle
    for _ in range(200):
        if engine_net_torque(engine, w, throttle) < 0.0:
            return w
        w *= 1.02
    raise ValueError("engine torque never falls below zero; check the governor / table end")


def match(engine: DieselEngine, converter: Converter, omega_t: ArrayLike, throttle: float = 1.0) -> MatchingResult:
    """Matching points for an array of turbine speeds (rad/s) at ``throttle`` (default full)."""
    wt = np.asarray(omega_t, dtype=float).reshape(-1)
    wp = np.array([match_point(engine, converter, float(w), throttle) for w in wt])
    m_p, m_t = converter.torques(np.nan_to_num(wp), wt)
    m_p = np.where(np.isfinite(wp), m_p, np.nan)
    m_t = np.where(np.isfinite(wp), m_t, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        i = wt / wp
        kh = m_t / m_p
    return MatchingResult(wt, wp, m_p, m_t, i, kh, kh * i, m_p * wp, m_t * wt)


def stall_speed(engine: DieselEngine, converter: Converter, throttle: float = 1.0) -> float:
    """Engine speed (rad/s) with the turbine held at rest (converter stall) at ``throttle``."""
    return match_point(engine, converter, 0.0, throttle)


def k0_for_stall_speed(engine: DieselEngine, omega_stall: float, absorption: str = "paper") -> float:
    """The paper's ``K0`` that puts the full-throttle converter stall at ``omega_stall`` (rad/s).

    At stall ``M_e(omega_s) = omega_s^2/K(0)``; ``K(0) = K0 + 1`` for the ``"paper"`` absorption
    (as printed) and ``K0`` for ``"paper_normalised"``.
    """
    m_e = engine_net_torque(engine, omega_stall, 1.0)
    if m_e <= 0.0:
        raise ValueError(f"omega_stall = {omega_stall!r} rad/s is out of range: the engine gives no torque there")
    k_stall = omega_stall**2 / m_e
    if absorption == "paper":
        return k_stall - 1.0
    if absorption == "paper_normalised":
        return k_stall
    raise ValueError(f"absorption = {absorption!r}: allowed 'paper' or 'paper_normalised'")
