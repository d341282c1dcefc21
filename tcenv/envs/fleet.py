"""The vehicles of a randomised-vehicle env (``EnvConfig.vehicles``), each built into its core on first use.

A vehicle set's members are drawn once (milliseconds); a member's core (its simulator, observation tables,
target draws) costs about 70 ms to build, most of it the tractive curves. So each env keeps the cores of
the members it has driven, and the curves are kept once per process for all envs in it (SB3's
``DummyVecEnv`` holds its envs in one process): a vehicle's curves depend on nothing but the vehicle.
"""

from __future__ import annotations

from tcenv.analysis.tractive import TopSpeed, TractiveCurve, tractive_curves
from tcenv.analysis.vehicle_draw import VehicleDraw, vehicle_set_members
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.fields import ConfigError
from tcenv.config.presets import load_preset, preset_path
from tcenv.config.vehicle_sets import VehicleSet, load_vehicle_set
from tcenv.envs.config import EnvConfig
from tcenv.envs.core import AccelerationCore
from tcenv.envs.tractive_features import TRACTIVE_CURVE_POINTS

#: per process: (the vehicle set, all of it, and the centre preset's file) -> the members, and their curves
#: (the centre preset's under _CENTRE)
_MEMBERS: dict[tuple[str, str], list[VehicleDraw]] = {}
_CURVES: dict[tuple[str, str, int], list[TractiveCurve]] = {}
_CENTRE = -1  # the centre preset, in _CURVES' member index


def _fleet_key(vehicle_set: VehicleSet, preset: str) -> tuple[str, str]:
    # the whole set (seed, count, ranges), not its name: two files of one name draw different vehicles
    return repr(vehicle_set), str(preset_path(preset).resolve())


def fleet_members(vehicle_set: VehicleSet, preset: str) -> list[VehicleDraw]:
    """The members of ``vehicle_set`` around ``preset`` (drawn once per process)."""
    key = _fleet_key(vehicle_set, preset)
    if key not in _MEMBERS:
        _MEMBERS[key] = vehicle_set_members(vehicle_set, load_preset(preset))
    return _MEMBERS[key]


class Fleet:
    """The vehicles of ``config.vehicles`` around ``config.preset`` and their cores (one vehicle each, N = 1)."""

    def __init__(self, config: EnvConfig, continuous: bool, version: int) -> None:
        if config.vehicles is None:
            raise ConfigError("env.vehicles is None: a fleet needs a vehicle set")
        self.config = config
        self.continuous = continuous
        self.version = version
        self.vehicle_set = load_vehicle_set(config.vehicles)
        self.members = fleet_members(self.vehicle_set, config.preset)
        self._key = _fleet_key(self.vehicle_set, config.preset)
        self._cores: dict[int, AccelerationCore] = {}
        self._centre: tuple[float, float] | None = None  # the centre's top speed (m/s) and mass (kg)

    def __len__(self) -> int:
        return len(self.members)

    def core(self, k: int) -> AccelerationCore:
        """The core of member ``k`` (built on first use)."""
        if not 0 <= k < len(self.members):
            raise ConfigError(f"vehicle {k!r} is out of range: allowed 0 <= vehicle < {len(self.members)} "
                              f"(vehicle set {self.vehicle_set.key})")
        if k not in self._cores:
            vehicle = self.members[k].config
            scales = self.draw_scales(k) if self.config.random_follow_vehicle else (1.0, 1.0)
            self._cores[k] = AccelerationCore(self.config, 1, self.continuous, self.version, vehicle=vehicle,
                                              curves=self._curves(k), draw_scales=scales)
        return self._cores[k]

    def draw_scales(self, k: int) -> tuple[float, float]:
        """Member ``k``'s top speed (flat road, no payload) and mass over the centre preset's.

        What its random draws' speeds and payloads are scaled by where ``random_follow_vehicle`` is on.
        """
        if self._centre is None:  # once per fleet: every member's scales divide by it
            centre = load_preset(self.config.preset)
            self._centre = (self._top_speed(centre, _CENTRE), centre.vehicle.mass_kg)
        top, mass = self._centre
        vehicle = self.members[k].config
        return self._top_speed(vehicle, k) / top, vehicle.vehicle.mass_kg / mass

    def _curves(self, k: int) -> list[TractiveCurve]:
        key = (*self._key, k)
        if key not in _CURVES:
            vehicle = load_preset(self.config.preset) if k == _CENTRE else self.members[k].config
            _CURVES[key] = tractive_curves(vehicle.build(), n=TRACTIVE_CURVE_POINTS)
        return _CURVES[key]

    def _top_speed(self, vehicle: DrivelineConfig, k: int) -> float:
        d = vehicle.build()
        return TopSpeed(d, curves=self._curves(k))(d.body.mass, 0.0, d.soil("road").rolling_coefficient)
