"""Draw vehicles around a centre preset: the members of a vehicle set (``tcenv.config.vehicle_sets``).

A draw scales the centre's engine (power, rated speed, the shape of its full-load curve), redraws its
converter within the paper's minimal data (``eta1``, ``i1``, ``Kh0``, and ``K0`` from a drawn stall speed,
so that the converter stays matched to the drawn engine), stretches the ratio spread about top gear, and
scales the final drive (where the ranges say so, also with the load: mass over peak torque), the mass and
the tyre; clutch capacities and friction follow the peak torque.
Every drawn vehicle is a ``DrivelineConfig`` that passed the configuration checks and built its physics;
a draw that does not (a cubic converter outside its validity bound) is drawn again. The draws of a set
come from its own seed, so a set is the same vehicles on every machine.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from tcenv import units
from tcenv.analysis.matching import k0_for_stall_speed
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.fields import ConfigError
from tcenv.config.vehicle_sets import VehicleRanges, VehicleSet

MAX_DRAWS_PER_VEHICLE = 1000  # rejected draws (invalid physics, inside an excluded box) before giving up


@dataclasses.dataclass(frozen=True)
class VehicleDraw:
    """One drawn vehicle: its configuration and the factors it was drawn with (``VehicleRanges``' keys)."""

    config: DrivelineConfig
    factors: dict[str, Any]


def draw_factors(ranges: VehicleRanges, rng: np.random.Generator) -> dict[str, Any]:
    """One draw of every range (log-uniform where ``ranges.log_uniform`` says), and a torque curve.

    In ``VehicleRanges.range_names()`` order, the torque curve after the ranges of the train set's keys and
    before the optional ones, so that a set without them draws what it drew before they existed.
    """
    out: dict[str, Any] = {}
    names = ranges.drawn_names()
    optional = [n for n in names if n in ranges.optional_names()]
    for name in [n for n in names if n not in optional]:
        out[name] = _draw_range(getattr(ranges, name), name in ranges.log_uniform, rng)
    out["torque_curve"] = ranges.torque_curves[int(rng.integers(len(ranges.torque_curves)))]
    for name in optional:
        out[name] = _draw_range(getattr(ranges, name), name in ranges.log_uniform, rng)
    return out


def _draw_range(bounds: tuple[float, float], log: bool, rng: np.random.Generator) -> float:
    lo, hi = bounds
    if log:
        return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
    return float(rng.uniform(lo, hi))


def final_drive_factor(factors: dict[str, Any]) -> float:
    """The final drive over the centre's: ``final_drive_scale * (mass_scale / torque_scale) ** exponent``.

    ``torque_scale = power_scale / rated_speed_scale`` (the peak torque's); the exponent is 0 where the
    draw has no ``final_drive_load_exponent``. With 1 the first gear's tractive force per weight is the
    centre's times ``final_drive_scale`` over the tyre's scale.
    """
    s_torque = factors["power_scale"] / factors["rated_speed_scale"]
    exponent = factors.get("final_drive_load_exponent", 0.0)
    return float(factors["final_drive_scale"] * (factors["mass_scale"] / s_torque) ** exponent)


def build_vehicle(centre: DrivelineConfig, factors: dict[str, Any], name: str) -> DrivelineConfig:
    """The centre preset changed by ``factors`` (see the module docstring); raises ``ConfigError`` if invalid.

    The centre needs a Leiderman engine and a cubic converter (the draw changes their parameters).
    """
    e, c, gb, v, cl = centre.engine, centre.converter, centre.gearbox, centre.vehicle, centre.clutches
    if e.model != "leiderman" or c.model != "cubic":
        raise ConfigError(f"vehicle ranges need a centre with engine.model = 'leiderman' and converter.model = "
                          f"'cubic'; {centre.name!r} has {e.model!r} and {c.model!r}")
    assert e.max_power_kw is not None and e.rated_speed_rpm is not None and e.high_idle_rpm is not None
    assert e.friction_speed_rpm is not None and e.friction_torque_nm is not None
    s_speed = factors["rated_speed_scale"]
    s_torque = factors["power_scale"] / s_speed  # peak torque ~ power / speed
    engine = e.replace(
        max_power_kw=e.max_power_kw * factors["power_scale"],
        rated_speed_rpm=e.rated_speed_rpm * s_speed,
        high_idle_rpm=e.high_idle_rpm * s_speed,
        leiderman_coefficients=factors["torque_curve"],
        friction_speed_rpm=tuple(x * s_speed for x in e.friction_speed_rpm),
        friction_torque_nm=tuple(x * s_torque for x in e.friction_torque_nm),
        inertia_kgm2=e.inertia_kgm2 * factors["power_scale"],
    )
    built_engine = engine.build()
    omega_stall = factors["stall_speed_fraction"] * float(units.rpm_to_rad_s(e.rated_speed_rpm * s_speed))
    try:
        k0 = k0_for_stall_speed(built_engine, omega_stall, c.absorption)
    except ValueError as exc:
        raise ConfigError(f"converter: {exc}") from None
    converter = c.replace(eta1=factors["converter_eta1"], i1=factors["converter_i1"], kh0=factors["converter_kh0"],
                          k0=k0)
    top = gb.ratios[-1]
    ratios = tuple(top * (r / top) ** factors["ratio_spread_scale"] for r in gb.ratios)
    gearbox = gb.replace(ratios=ratios, final_drive=gb.final_drive * final_drive_factor(factors))
    s_r, s_m = factors["wheel_radius_scale"], factors["mass_scale"]
    vehicle = v.replace(mass_kg=v.mass_kg * s_m, wheel_radius_m=v.wheel_radius_m * s_r,
                        wheel_inertia_kgm2=v.wheel_inertia_kgm2 * s_m * s_r**2)
    clutches = cl.replace(lockup_capacity_nm=cl.lockup_capacity_nm * s_torque,
                          shift_capacity_nm=cl.shift_capacity_nm * s_torque,
                          lockup_engage_s=factors["lockup_engage_s"], shift_ramp_s=factors["shift_ramp_s"],
                          max_engine_speed_rpm=cl.max_engine_speed_rpm * s_speed)
    cfg = centre.replace(name=name, description=f"drawn around {centre.name}", engine=engine, converter=converter,
                         gearbox=gearbox, vehicle=vehicle, clutches=clutches)
    try:
        cfg.build()  # the physics' own checks (the cubic converter's validity bound among them)
    except ValueError as exc:
        raise ConfigError(f"{name}: {exc}") from None
    return cfg


def draw_vehicle(centre: DrivelineConfig, ranges: VehicleRanges, rng: np.random.Generator, name: str,
                 outside: VehicleRanges | None = None) -> VehicleDraw:
    """A valid vehicle drawn from ``ranges`` around ``centre`` (and not inside ``outside``)."""
    for _ in range(MAX_DRAWS_PER_VEHICLE):
        factors = draw_factors(ranges, rng)
        if outside is not None and outside.contains(factors):
            continue
        try:
            return VehicleDraw(build_vehicle(centre, factors, name), factors)
        except ConfigError:
            continue
    raise ConfigError(f"{name}: {MAX_DRAWS_PER_VEHICLE} draws around {centre.name!r} gave no valid vehicle "
                      f"(ranges: {ranges.to_mapping()})")


def vehicle_set_members(vehicle_set: VehicleSet, centre: DrivelineConfig) -> list[VehicleDraw]:
    """The ``count`` vehicles of ``vehicle_set`` around ``centre``, drawn from the set's seed in order.

    Member ``k`` is named ``"<set>-<k>"``; the same set and centre give the same members everywhere. A union's
    members are its parts' (each drawn from its own seed), in order, renamed so.
    """
    if vehicle_set.parts:
        drawn = [m for part in vehicle_set.parts for m in vehicle_set_members(part, centre)]
        return [VehicleDraw(m.config.replace(name=f"{vehicle_set.name}-{k:03d}"), m.factors)
                for k, m in enumerate(drawn)]
    if vehicle_set.ranges is None:
        raise ConfigError(f"vehicle set {vehicle_set.key} has neither ranges nor parts")
    rng = np.random.default_rng(vehicle_set.seed)
    return [draw_vehicle(centre, vehicle_set.ranges, rng, f"{vehicle_set.name}-{k:03d}", vehicle_set.outside)
            for k in range(vehicle_set.count)]
