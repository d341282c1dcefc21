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
