"""Unit conversions at the edges of the package.

Inside tcenv everything is SI: angular speed in rad/s, torque in N*m, speed in m/s.
The torque-converter capacity conventions of ``docs/design.md`` (section 5) are bridged here to the
seed paper's absorption coefficient ``K = omega^2 / M_impeller`` (omega in rad/s, M in N*m).
Every function works on floats and on numpy arrays.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

RPM_TO_RAD_S = math.pi / 30.0
M_S_TO_KMH = 3.6  # 1 m/s in km/h (3600 s/h / 1000 m/km)
KMH_TO_M_S = 1.0 / M_S_TO_KMH
J_PER_KWH = 3.6e6  # 1 kWh in J
G_PER_KG = 1000.0
LBF_FT_TO_NM = 1.3558179483314004  # 1 lbf*ft in N*m (exact definition of lbf and ft)
STANDARD_GRAVITY = 9.80665  # m/s^2


def rpm_to_rad_s(n_rpm: ArrayLike) -> np.ndarray:
    """Engine/shaft speed in rpm -> angular speed in rad/s."""
    return np.asarray(n_rpm, dtype=float) * RPM_TO_RAD_S


def rad_s_to_rpm(omega_rad_s: ArrayLike) -> np.ndarray:
    """Angular speed in rad/s -> rpm."""
    return np.asarray(omega_rad_s, dtype=float) / RPM_TO_RAD_S


def kmh_to_m_s(v_kmh: ArrayLike) -> np.ndarray:
    """Vehicle speed in km/h -> m/s."""
    return np.asarray(v_kmh, dtype=float) * KMH_TO_M_S


def m_s_to_kmh(v_m_s: ArrayLike) -> np.ndarray:
    """Vehicle speed in m/s -> km/h."""
    return np.asarray(v_m_s, dtype=float) / KMH_TO_M_S


def grade_percent_to_angle(grade_pct: ArrayLike) -> np.ndarray:
    """Road grade in percent (rise/run * 100) -> slope angle in rad."""
    return np.arctan(np.asarray(grade_pct, dtype=float) / 100.0)


def angle_to_grade_percent(alpha_rad: ArrayLike) -> np.ndarray:
    """Slope angle in rad -> road grade in percent."""
    return np.tan(np.asarray(alpha_rad, dtype=float)) * 100.0


# --- torque-converter capacity conventions -> K = omega^2 / M in SI -------------------------


def capacity_factor_to_k(c_si: ArrayLike) -> np.ndarray:
    """Capacity factor ``C = omega/sqrt(M)`` (rad/s, N*m; Chrono) -> ``K = C^2``."""
    return np.asarray(c_si, dtype=float) ** 2


def k_to_capacity_factor(k_si: ArrayLike) -> np.ndarray:
    """``K = omega^2/M`` (SI) -> capacity factor ``C = sqrt(K)``."""
    return np.sqrt(np.asarray(k_si, dtype=float))


_SAE_TO_SI = RPM_TO_RAD_S / math.sqrt(LBF_FT_TO_NM)


def sae_k_factor_to_k(k_sae: ArrayLike) -> np.ndarray:
    """SAE K-factor in rpm/sqrt(lbf*ft) -> ``K`` in SI.

    ``C_SI = K_SAE * (pi/30) / sqrt(1.35582)``, then ``K = C_SI^2``.
    """
    return (np.asarray(k_sae, dtype=float) * _SAE_TO_SI) ** 2


def k_to_sae_k_factor(k_si: ArrayLike) -> np.ndarray:
    """``K`` in SI -> SAE K-factor in rpm/sqrt(lbf*ft)."""
    return np.sqrt(np.asarray(k_si, dtype=float)) / _SAE_TO_SI


def lambda_to_k(
    lambda_value: ArrayLike, diameter_m: float, density_kg_m3: float, gravity_m_s2: float
) -> np.ndarray:
    """Lambda convention (Modelica TC_lambda) -> ``K`` in SI.

    There ``M = rho*g*lambda*n^2*D^5`` with ``n`` in rpm, so
    ``K = omega^2/M = 1 / (rho*g*lambda*D^5*(30/pi)^2)``. ``lambda_value`` is the plain lambda
    (not the tabulated lambda*1e6) in min^2/(m*rev^2).
    """
    lam = np.asarray(lambda_value, dtype=float)
    return 1.0 / (density_kg_m3 * gravity_m_s2 * lam * diameter_m**5 * (1.0 / RPM_TO_RAD_S) ** 2)


def k_to_lambda(k_si: ArrayLike, diameter_m: float, density_kg_m3: float, gravity_m_s2: float) -> np.ndarray:
    """``K`` in SI -> lambda (min^2/(m*rev^2)) for the given diameter, density and gravity."""
    k = np.asarray(k_si, dtype=float)
    return 1.0 / (density_kg_m3 * gravity_m_s2 * k * diameter_m**5 * (1.0 / RPM_TO_RAD_S) ** 2)


_OMEGA_1000_RPM = 1000.0 * RPM_TO_RAD_S


def mp1000_to_k(torque_at_1000rpm_nm: ArrayLike) -> np.ndarray:
    """VDI convention MP1000 (impeller torque in N*m at 1000 rpm impeller speed) -> ``K`` in SI."""
    return _OMEGA_1000_RPM**2 / np.asarray(torque_at_1000rpm_nm, dtype=float)


def k_to_mp1000(k_si: ArrayLike) -> np.ndarray:
    """``K`` in SI -> MP1000, the impeller torque in N*m at 1000 rpm."""
    return _OMEGA_1000_RPM**2 / np.asarray(k_si, dtype=float)
