"""The assembled driveline: engine, converter, gearbox and vehicle body, as physics objects.

Built from a validated ``tcenv.config.DrivelineConfig`` (``config.build()``) or by hand.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from tcenv.physics.converter import Converter
from tcenv.physics.engine import DieselEngine
from tcenv.physics.gearbox import Gearbox
from tcenv.physics.jit import jitable


@jitable
def kinetic_energy(j_engine, j_turbine, j_wheels, wheel_radius, mass, w_e, w_t, w_w, w_v):
    """Kinetic energy (J) of the four nodes.

    Engine + impeller, turbine + gearbox input, wheels, and the vehicle mass as ``m r^2`` at its
    equivalent wheel speed ``w_v`` (inertias kg*m^2, radius m, mass kg, speeds rad/s). Floats in the
    kernel, arrays in the energy audit: the same operations, the same bits.
    """
    r = wheel_radius
    return 0.5 * (j_engine * w_e * w_e + j_turbine * w_t * w_t + j_wheels * w_w * w_w + mass * r * r * w_v * w_v)


@dataclasses.dataclass(frozen=True)
class Soil:
    """Ground: rolling-resistance coefficient and tyre adhesion coefficient (both dimensionless)."""

    name: str
    rolling_coefficient: float
    adhesion: float


@dataclasses.dataclass(frozen=True)
class VehicleBody:
    """Mass and geometry of the vehicle (SI).

    Attributes:
        mass: total mass incl. payload (kg); wheel_radius: dynamic radius (m);
        wheel_inertia: all wheels, axle shafts and brakes at wheel speed (kg*m^2);
        drag_area: Cd*A (m^2); air_density (kg/m^3); gravity (m/s^2).
    """

    mass: float
    wheel_radius: float
    wheel_inertia: float
    drag_area: float
    air_density: float
    gravity: float


@dataclasses.dataclass(frozen=True)
class Driveline:
    """Engine + converter (with lock-up) + gearbox + vehicle.

    ``impeller_inertia`` joins the engine node, ``input_inertia`` (turbine + gearbox input) is the
    turbine node; both in kg*m^2.
    """

    engine: DieselEngine
    converter: Converter
    gearbox: Gearbox
    body: VehicleBody
    impeller_inertia: float
    input_inertia: float
    soils: Mapping[str, Soil]

    @property
    def engine_node_inertia(self) -> float:
        """Engine + impeller inertia (kg*m^2)."""
        return self.engine.inertia + self.impeller_inertia

    def with_mass(self, mass: float) -> Driveline:
        """The same driveline with another total vehicle mass (kg), e.g. with a payload."""
        if not mass > 0:
            raise ValueError(f"mass = {mass!r} is out of range: allowed > 0 kg")
        return dataclasses.replace(self, body=dataclasses.replace(self.body, mass=float(mass)))

    def soil(self, name: str) -> Soil:
        if name not in self.soils:
            raise ValueError(f"soil = {name!r} is unknown: allowed one of {sorted(self.soils)}")
        return self.soils[name]
