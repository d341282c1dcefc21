"""Torque-converter formulas, each written once (see ``tcenv.physics.jit``).

Notation (paper and docs/design.md section 1): speed ratio ``i = omega_turbine / omega_impeller``,
``eta1`` peak efficiency at ``i1``, ``kh0`` stall torque ratio, ``k0`` stall absorption coefficient,
``c_cpl`` slope of the coupling line (0.95 in the paper, eq. 12). SI units: omega in rad/s,
torque in N*m, absorption coefficient ``K = omega^2 / M_impeller`` in (rad/s)^2/(N*m).

The efficiency and torque-ratio formulas have no branches and accept floats or numpy arrays.
``converter_torques`` works on floats (it branches on the operating region) and is what both the
time-domain simulator and the steady-state analysis call.
"""

from __future__ import annotations

import numpy as np

from tcenv.physics.interpolation import interp
from tcenv.physics.jit import jitable, jitable_flat

# model kinds
QUADRATIC = 0
CUBIC = 1
TABLE = 2

# absorption variants of the paper's eq. (18)
ABSORPTION_PAPER = 0  # K = K0 + e^i/(1-i) as printed (K(0) = K0 + 1)
ABSORPTION_PAPER_NORMALISED = 1  # K = K0 - 1 + e^i/(1-i), so that K(0) = K0 as the paper claims
ABSORPTION_TABLE = 2
ABSORPTION_VARIANTS = {"paper": ABSORPTION_PAPER, "paper_normalised": ABSORPTION_PAPER_NORMALISED}


@jitable
def efficiency_quadratic(i, eta1, i1):
    """Converter-branch efficiency of the 2nd-order model, paper eq. (10).

    ``eta = eta1/i1 * i * (2 - i/i1)``.
    """
    return eta1 / i1 * i * (2.0 - i / i1)


@jitable
def torque_ratio_quadratic(i, eta1, i1):
    """Converter-branch torque ratio of the 2nd-order model, paper eq. (15).

    ``Kh = eta1/i1 * (2 - i/i1)``; ``Kh(0) = 2*eta1/i1``.
    """
    return eta1 / i1 * (2.0 - i / i1)


@jitable
def efficiency_cubic(i, eta1, i1, kh0):
    """Converter-branch efficiency of the 3rd-order model, paper eq. (11) **corrected**.

    With ``x = i/i1``: ``eta = (kh0*i1 - 2*eta1)*x^3 + (3*eta1 - 2*kh0*i1)*x^2 + kh0*i1*x``.
    The paper prints the last term as ``kh0*x``; that form breaks its own conditions (5) and (7).
    The corrected term ``kh0*i1*x = kh0*i`` satisfies all four: eta(0)=0, eta(i1)=eta1,
    eta'(i1)=0 and eta/i -> kh0 as i -> 0.
    """
    x = i / i1
    return (kh0 * i1 - 2.0 * eta1) * x**3 + (3.0 * eta1 - 2.0 * kh0 * i1) * x**2 + kh0 * i1 * x


@jitable
def efficiency_cubic_as_printed(i, eta1, i1, kh0):
    """Paper eq. (11) exactly as printed (last term ``kh0*i/i1``). Wrong; kept to show the erratum."""
    x = i / i1
    return (kh0 * i1 - 2.0 * eta1) * x**3 + (3.0 * eta1 - 2.0 * kh0 * i1) * x**2 + kh0 * x


@jitable
def torque_ratio_cubic(i, eta1, i1, kh0):
    """Converter-branch torque ratio of the corrected 3rd-order model, eq. (16) = eq. (11)/i.

    Written without the division so that it holds at i = 0 (value ``kh0``).
    """
    x = i / i1
    return (kh0 * i1 - 2.0 * eta1) * x * x / i1 + (3.0 * eta1 - 2.0 * kh0 * i1) * x / i1 + kh0


@jitable
def model_torque_ratio(i, kind, eta1, i1, kh0, c_cpl):
    """Torque ratio of the paper's model including the coupling line, eq. (13)/(14) divided by i.

    ``Kh = max(Kh_branch(i), c_cpl)``. ``kind`` is QUADRATIC or CUBIC. ``i`` in [0, 1].
    """
    if kind == QUADRATIC:
        kh = torque_ratio_quadratic(i, eta1, i1)
    else:
        kh = torque_ratio_cubic(i, eta1, i1, kh0)
    return np.maximum(kh, c_cpl)


@jitable
def inverse_absorption_paper(i, k0, variant):
    """``1/K(i)`` of the paper's eq. (18), evaluated without dividing by zero at i -> 1.

    ``1/K = (1 - i) / (K0'*(1 - i) + e^i)`` with ``K0' = K0`` ("paper", as printed) or
    ``K0 - 1`` ("paper_normalised", so that K(0) = K0). Valid for 0 <= i <= 1; 0 at i = 1.
    """
    k0_eff = k0 if variant == ABSORPTION_PAPER else k0 - 1.0
    return (1.0 - i) / (k0_eff * (1.0 - i) + np.exp(i))


@jitable_flat
def torque_ratio_at(i, kind, eta1, i1, kh0, c_cpl, tab_kh_i, tab_kh, tab_kh_d, kh_mode):
    """Torque ratio ``M_turbine/M_impeller`` at speed ratio ``i`` (float) for any model kind.

    ``i < 0`` holds the ``i = 0`` value (counter-rotation); ``i > 1`` clamps to ``i = 1``.
    """
    ic = min(max(i, 0.0), 1.0)
    if kind == TABLE:
        return interp(ic, tab_kh_i, tab_kh, tab_kh_d, kh_mode)
    return model_torque_ratio(ic, kind, eta1, i1, kh0, c_cpl)


@jitable_flat
def inverse_absorption_at(i, absorption, k0, tab_k_i, tab_invk, tab_invk_d, k_mode):
    """``1/K`` at speed ratio ``i`` (float), clamped to [0, 1].

    Tables are interpolated in 1/K, which stays finite (-> 0) towards the coupling point i = 1.
    """
    ic = min(max(i, 0.0), 1.0)
    if absorption == ABSORPTION_TABLE:
        return max(interp(ic, tab_k_i, tab_invk, tab_invk_d, k_mode), 0.0)
    return inverse_absorption_paper(ic, k0, absorption)


@jitable_flat
def converter_torques(
    omega_p, omega_t, kind, eta1, i1, kh0, c_cpl, absorption, k0,
    tab_kh_i, tab_kh, tab_kh_d, kh_mode, tab_k_i, tab_invk, tab_invk_d, k_mode,
):
    """Impeller and turbine torques ``(M_p, M_t)`` in N*m for impeller/turbine speeds in rad/s.

    Sign convention: ``M_p`` is the load the converter puts on the impeller (engine) shaft,
    ``M_t`` the torque it delivers to the turbine (gearbox input) shaft. Regions:

    - drive, ``0 <= omega_t < omega_p``: ``i = omega_t/omega_p``, ``M_p = omega_p^2/K(i)`` (eq. 17),
      ``M_t = Kh(i)*M_p``;
    - counter-rotation, ``omega_t < 0 < omega_p``: the ``i = 0`` (stall) values;
    - overrun, ``omega_t > omega_p``: the vehicle drives the engine; the converter acts as a
      coupling in reverse (torque ratio 1) with the roles of the wheels swapped:
      ``j = omega_p/omega_t`` (clamped to >= 0), ``M = omega_t^2/K(j)``, ``M_p = M_t = -M``;
    - ``omega_p <= 0`` and ``omega_t <= omega_p``, or ``omega_t <= 0`` in overrun: no torque.

    Every region tends to zero torque at ``omega_p = omega_t`` (K -> inf at i -> 1), so the
    torques are continuous in both speeds. Departure from the design brief's "impeller speed <= 0: no
    torque": in overrun with a forward-turning turbine the torque is kept (j clamped to 0), since
    zeroing it would make the torque jump at omega_p = 0; the engine is stalled there anyway.
    """
    if omega_p >= omega_t:
        if omega_p <= 0.0:
            return 0.0, 0.0
        i = omega_t / omega_p
        inv_k = inverse_absorption_at(i, absorption, k0, tab_k_i, tab_invk, tab_invk_d, k_mode)
        m_p = omega_p * omega_p * inv_k
        kh = torque_ratio_at(i, kind, eta1, i1, kh0, c_cpl, tab_kh_i, tab_kh, tab_kh_d, kh_mode)
        return m_p, kh * m_p
    if omega_t <= 0.0:
        return 0.0, 0.0
    j = max(omega_p / omega_t, 0.0)
    inv_k = inverse_absorption_at(j, absorption, k0, tab_k_i, tab_invk, tab_invk_d, k_mode)
    m = omega_t * omega_t * inv_k
    return -m, -m
