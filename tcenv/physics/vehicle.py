"""Vehicle longitudinal physics: resistances, adhesion and the inertia of the whole vehicle.

Slope angle ``alpha`` in rad (positive uphill), speed ``v`` in m/s, forces in N.
"""

from __future__ import annotations

import math

from tcenv.physics.jit import jitable


@jitable
def rolling_resistance(f_roll, mass, g, alpha):
    """Rolling resistance magnitude ``f*m*g*cos(alpha)`` (opposes motion)."""
    return f_roll * mass * g * math.cos(alpha)


@jitable
def grade_force(mass, g, alpha):
    """Downhill component of weight ``m*g*sin(alpha)`` (positive resists an uphill climb)."""
    return mass * g * math.sin(alpha)


@jitable
def aero_drag(rho_air, drag_area, v):
    """Aerodynamic drag ``0.5*rho*CdA*v*|v|`` (signed with v, no wind)."""
    return 0.5 * rho_air * drag_area * v * abs(v)


@jitable
def adhesion_limit(phi, mass, g, alpha):
    """Largest traction force the tyres can transmit, ``phi*m*g*cos(alpha)`` (all wheels driven)."""
    return phi * mass * g * math.cos(alpha)


@jitable
def road_load(v, f_roll, mass, g, alpha, rho_air, drag_area):
    """Steady resistance at forward speed ``v >= 0``: rolling + grade + aero (N)."""
    return rolling_resistance(f_roll, mass, g, alpha) + grade_force(mass, g, alpha) + aero_drag(
        rho_air, drag_area, v
    )


@jitable
def equivalent_mass(mass, wheel_radius, j_wheels, j_input, j_engine, overall_ratio, locked):
    """Translational mass equivalent of the vehicle with its rotating parts (kg).

    ``m + (J_wheels + J_input*(ig*i0)^2 [+ J_engine*(ig*i0)^2 when the converter is locked]) / r^2``;
    ``J_input`` is turbine + gearbox input; divided by ``m`` this is the mass factor ``delta``.
    """
    j = j_wheels + j_input * overall_ratio * overall_ratio
    if locked:
        j += j_engine * overall_ratio * overall_ratio
    return mass + j / (wheel_radius * wheel_radius)


@jitable
def lockup_speed_gain(j_engine, w_e, w_t, overall_ratio, wheel_radius, mass_eq_locked):
    """Vehicle speed gained (m/s) when the lock-up clutch closes on its own angular momentum.

    The clutch joins the engine node (``j_engine``, kg*m^2, at ``w_e``) to the turbine side at ``w_t``
    (rad/s); with no other torque acting while it closes, the angular momentum across it is conserved,
    so both meet at ``(J_e w_e + J_out w_t) / (J_e + J_out)``, where ``J_out = m_eq,conv r^2 / i^2`` is the
    vehicle with its rotating parts referred to the turbine. At the wheel that is
    ``dv = J_e i (w_e - w_t) / (r m_eq,locked)``, ``m_eq,locked`` the equivalent mass with the engine
    (``equivalent_mass(..., locked=True)``, kg) and ``i`` the overall ratio. Not from the paper: a
    consequence of its node model (engine node, turbine node, wheel). The engine's torque and the road
    load during the engagement (0.3 s) are left out, so it is an estimate of what the engine's inertia
    gives; negative where the turbine turns faster than the engine.
    """
    return j_engine * overall_ratio * (w_e - w_t) / (wheel_radius * mass_eq_locked)
