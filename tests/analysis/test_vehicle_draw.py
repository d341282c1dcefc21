"""Drawn vehicles: valid, reproducible, inside their ranges, and what the draw derives holds its definition."""

import numpy as np
import pytest

from tcenv import units
from tcenv.analysis.matching import stall_speed
from tcenv.analysis.vehicle_draw import (
    build_vehicle,
    draw_factors,
    draw_vehicle,
    final_drive_factor,
    vehicle_set_members,
)
from tcenv.config.fields import ConfigError
from tcenv.config.presets import load_preset
from tcenv.config.vehicle_sets import VehicleRanges, load_vehicle_set

CENTRE = load_preset("paper-14t")


def test_a_set_draws_the_same_vehicles_every_time():
    s = load_vehicle_set("train")
    a, b = vehicle_set_members(s, CENTRE), vehicle_set_members(s, CENTRE)
    assert len(a) == 256 and [m.config.to_mapping() for m in a] == [m.config.to_mapping() for m in b]
    assert [m.config.name for m in a[:3]] == ["train-000", "train-001", "train-002"]
    # distinct vehicles, and another seed draws others
    assert len({m.config.vehicle.mass_kg for m in a}) == 256
    other = vehicle_set_members(load_vehicle_set("interpolation"), CENTRE)
    assert {m.config.vehicle.mass_kg for m in other}.isdisjoint(m.config.vehicle.mass_kg for m in a)


@pytest.mark.parametrize("name", ["train", "interpolation", "extrapolation"])
def test_every_member_builds_and_lies_in_its_ranges(name):
    s = load_vehicle_set(name)
    for m in vehicle_set_members(s, CENTRE)[:32]:
        m.config.build()  # the physics' checks pass
        assert s.ranges.contains(m.factors)
        if s.outside is not None:  # outside the training box in at least one factor
            assert not s.outside.contains(m.factors)


def test_the_draw_keeps_its_definitions():
    rng = np.random.default_rng(5)
    f = draw_factors(VehicleRanges(), rng)
    cfg = build_vehicle(CENTRE, f, "probe")
    d, d0 = cfg.build(), CENTRE.build()
    # K0 puts the full-throttle converter stall at the drawn fraction of the drawn rated speed
    w_rated = units.rpm_to_rad_s(CENTRE.engine.rated_speed_rpm * f["rated_speed_scale"])
    assert stall_speed(d.engine, d.converter) == pytest.approx(f["stall_speed_fraction"] * w_rated, rel=1e-6)
    # the spread (1st / 6th) is the centre's raised to the drawn exponent; top gear unchanged
    r, r0 = cfg.gearbox.ratios, CENTRE.gearbox.ratios
    assert r[-1] == r0[-1] and r[0] / r[-1] == pytest.approx((r0[0] / r0[-1]) ** f["ratio_spread_scale"])
    assert np.all(np.diff(r) < 0)
    # power at rated speed and the peak torque scale with the drawn factors (Leiderman's curve)
    p_w = float(d.engine.full_load_power(w_rated))
    assert p_w == pytest.approx(CENTRE.engine.max_power_kw * 1e3 * f["power_scale"], rel=1e-6)
    s_torque = f["power_scale"] / f["rated_speed_scale"]
    assert cfg.clutches.lockup_capacity_nm == pytest.approx(CENTRE.clutches.lockup_capacity_nm * s_torque)
    assert cfg.vehicle.mass_kg == pytest.approx(CENTRE.vehicle.mass_kg * f["mass_scale"])
    assert d.body.wheel_radius == pytest.approx(d0.body.wheel_radius * f["wheel_radius_scale"])
    assert cfg.engine.leiderman_coefficients == f["torque_curve"]


def test_a_centre_whose_engine_is_a_table_cannot_be_drawn_around():
    f = draw_factors(VehicleRanges(), np.random.default_rng(0))
    with pytest.raises(ConfigError, match=r"need a centre with engine\.model = 'leiderman'"):
        build_vehicle(load_preset("fmtv"), f, "x")


def test_an_invalid_draw_is_drawn_again():
    # Kh0 up to 3.4 breaks the cubic converter's bound Kh0 < 3 eta1 / i1 (2.93-3.3 here) for part of the draws
    ranges = VehicleRanges(converter_kh0=(2.0, 3.4))
    bad = {**draw_factors(ranges, np.random.default_rng(0)), "converter_kh0": 3.4, "converter_eta1": 0.84,
           "converter_i1": 0.86}
    with pytest.raises(ConfigError, match=r"x: converter: kh0 = 3.4 is out of range"):
        build_vehicle(CENTRE, bad, "x")
    rng = np.random.default_rng(1)
    drawn = [draw_vehicle(CENTRE, ranges, rng, f"x{k}") for k in range(40)]
    kh0 = [m.factors["converter_kh0"] for m in drawn]
    assert max(kh0) > 2.93  # draws above the tightest bound were kept where their eta1 / i1 allowed them
    assert all(m.factors["converter_kh0"] < 3 * m.factors["converter_eta1"] / m.factors["converter_i1"] for m in drawn)


def test_a_set_without_the_optional_ranges_draws_as_before_them():
    # the ranges in order from the generator, then the torque curve; nothing drawn for the optional ones
    ranges = VehicleRanges()
    f = draw_factors(ranges, np.random.default_rng(11))
    rng = np.random.default_rng(11)
    expected = {name: rng.uniform(*getattr(ranges, name)) for name in ranges.drawn_names()}
    expected["torque_curve"] = ranges.torque_curves[int(rng.integers(len(ranges.torque_curves)))]
    assert f == expected and "final_drive_load_exponent" not in f
    cfg = build_vehicle(CENTRE, f, "probe")
    assert cfg.gearbox.final_drive == pytest.approx(CENTRE.gearbox.final_drive * f["final_drive_scale"])


def test_the_final_drive_follows_the_load():
    f = {**draw_factors(VehicleRanges(), np.random.default_rng(2)), "mass_scale": 6.0, "power_scale": 1.5,
         "rated_speed_scale": 0.8, "final_drive_scale": 1.1, "final_drive_load_exponent": 1.0}
    cfg = build_vehicle(CENTRE, f, "hauler")
    torque_scale = 1.5 / 0.8
    assert final_drive_factor(f) == pytest.approx(1.1 * 6.0 / torque_scale)
    assert cfg.gearbox.final_drive == pytest.approx(CENTRE.gearbox.final_drive * 1.1 * 6.0 / torque_scale)
    # exponent 1: top gear's (the spread turns about it) rated tractive force per weight is the centre's times
    # final_drive_scale over the tyre's scale
    d, d0 = cfg.build(), CENTRE.build()

    def force_per_weight(drive, config):
        return (config.engine.max_power_kw * 1e3 / float(drive.engine.omega_rated) * drive.gearbox.overall_ratios[-1]
                / drive.body.wheel_radius / config.vehicle.mass_kg)

    assert force_per_weight(d, cfg) / force_per_weight(d0, CENTRE) == pytest.approx(
        1.1 / f["wheel_radius_scale"], rel=1e-9)
    half = build_vehicle(CENTRE, {**f, "final_drive_load_exponent": 0.5}, "x")
    assert half.gearbox.final_drive == pytest.approx(CENTRE.gearbox.final_drive * 1.1 * (6.0 / torque_scale) ** 0.5)


def test_a_log_uniform_range_is_drawn_so():
    ranges = load_vehicle_set("train-wide").ranges
    rng = np.random.default_rng(4)
    m = np.array([draw_factors(ranges, rng)["mass_scale"] for _ in range(4000)])
    lo, hi = ranges.mass_scale
    assert lo <= m.min() and m.max() <= hi
    # log-uniform: the median at the geometric mean, each decade's share by its log-length
    assert np.median(m) == pytest.approx(np.sqrt(lo * hi), rel=0.05)
    assert np.mean(m < 2.0) == pytest.approx(np.log(2.0 / lo) / np.log(hi / lo), abs=0.03)
    p = np.array([draw_factors(ranges, rng)["power_scale"] for _ in range(2000)])
    assert np.median(p) == pytest.approx(np.mean(ranges.power_scale), rel=0.05)  # uniform


def test_the_wide_set_reaches_a_hauler_top_speed():
    members = vehicle_set_members(load_vehicle_set("train-wide"), CENTRE)
    assert len(members) == 256
    masses = np.array([m.config.vehicle.mass_kg for m in members])
    assert masses.min() >= 0.7 * 14000 and masses.max() <= 9.0 * 14000 and np.mean(masses > 60000) > 0.15
    for m in members[:16]:
        m.config.build()
        assert load_vehicle_set("train-wide").ranges.contains(m.factors)


def test_a_unions_members_are_its_parts_in_order_renamed():
    mix = vehicle_set_members(load_vehicle_set("train-mix"), CENTRE)
    parts = (vehicle_set_members(load_vehicle_set("train"), CENTRE)
             + vehicle_set_members(load_vehicle_set("train-wide"), CENTRE))
    assert [m.config.name for m in mix[:2]] == ["train-mix-000", "train-mix-001"] and len(mix) == len(parts) == 512
    for m, p in zip(mix, parts, strict=True):
        assert m.factors == p.factors
        assert m.config.replace(name=p.config.name).to_mapping() == p.config.to_mapping()
