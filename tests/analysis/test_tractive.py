"""The tractive envelope against its defining conditions and a hand-computed locked curve."""

import math

import numpy as np
import pytest

from tcenv.analysis.tractive import TopSpeed, envelope_schedule, slope_speed, tractive_curves
from tcenv.config import load_preset
from tcenv.physics import vehicle as veh


@pytest.fixture(scope="module")
def paper():
    return load_preset("paper-14t").build()


def _acc(curve, v):
    return float(np.interp(v, curve.v, curve.acceleration)) if curve.v[0] <= v <= curve.v[-1] else -np.inf


@pytest.mark.parametrize("grade", [0.0, 0.08, 0.2])
def test_every_segment_is_the_best_curve_inside_it(paper, grade):
    alpha = math.atan(grade)
    env = envelope_schedule(paper, alpha, 0.015)
    curves = {(c.gear, c.locked): c for c in tractive_curves(paper, alpha, 0.015, n=400)}
    ends = [s[0] for s in env.segments[1:]] + [min(c.v[-1] for c in curves.values() if c.gear == 6)]
    for (v0, gear, locked), v1 in zip(env.segments, ends, strict=True):
        v = 0.5 * (v0 + v1)
        best_here = max(_acc(c, v) for (g, _), c in curves.items() if g == gear)
        assert _acc(curves[(gear, locked)], v) == pytest.approx(best_here, abs=1e-9)
        # no higher gear pulls harder (a lower one may: the schedule never shifts down again)
        if gear < 6:
            assert best_here >= max(_acc(c, v) for (g, _), c in curves.items() if g > gear)


def test_mode_changes_are_where_the_accelerations_cross(paper):
    alpha = math.atan(0.08)
    env = envelope_schedule(paper, alpha, 0.015)
    curves = {(c.gear, c.locked): c for c in tractive_curves(paper, alpha, 0.015, n=400)}
    step = 0.02  # m/s, about one grid cell of the envelope
    for (_, g0, l0), (v, g1, l1) in zip(env.segments, env.segments[1:], strict=False):
        if v > 20.0:
            break
        a0, a1 = _acc(curves[(g0, l0)], v), _acc(curves[(g1, l1)], v)
        # at the change the new curve has just overtaken the old one
        assert a1 >= a0 - 1e-3 and _acc(curves[(g1, l1)], v - step) <= _acc(curves[(g0, l0)], v - step) + 1e-3
    # converter in 1st, lock-up in 1st, then the converter working again after the upshift to 2nd
    assert [(g, lk) for _, g, lk in env.segments[:3]] == [(1, False), (1, True), (2, False)]
    assert env.lockup_v[0] < env.upshift_v[0] < env.lockup_v[1] < env.upshift_v[1]


def test_locked_first_gear_by_hand(paper):
    """a = (M_e(w) i eta / r - road load) / m_eq at one speed of the locked 1st gear."""
    b, gb = paper.body, paper.gearbox
    ratio, eta = gb.overall_ratio(1), gb.overall_efficiency(1)
    w_e = 0.8 * paper.engine.omega_rated
    v = w_e * b.wheel_radius / ratio
    force = float(paper.engine.full_load_torque(np.array([w_e]))[0]) * ratio * eta / b.wheel_radius
    m_eq = veh.equivalent_mass(b.mass, b.wheel_radius, b.wheel_inertia, paper.input_inertia,
                               paper.engine_node_inertia, ratio, True)
    load = veh.road_load(v, 0.015, b.mass, b.gravity, 0.0, b.air_density, b.drag_area)
    locked1 = next(c for c in tractive_curves(paper, 0.0, 0.015, n=400) if c.gear == 1 and c.locked)
    assert _acc(locked1, v) == pytest.approx((force - load) / m_eq, rel=2e-3)


def test_adhesion_caps_the_wheel_force(paper):
    """With little grip every curve is capped at phi m g cos(alpha): the 1st-gear converter, which pulls
    hardest at stall, loses its lead at low speed."""
    free = envelope_schedule(paper, 0.0, 0.015)
    slippery = envelope_schedule(paper, 0.0, 0.015, adhesion=0.15)
    assert free.segments[0][1:] == (1, False)
    assert slippery.upshift_v[0] <= free.upshift_v[0]
    assert slippery.segments != free.segments


@pytest.mark.parametrize("mass,grade,f_roll,phi", [(14000.0, 0.0, 0.015, None), (20000.0, 0.12, 0.015, 0.8),
                                                   (14000.0, 0.05, 0.1, 0.4), (22000.0, 0.2, 0.1, 0.4)])
def test_top_speed_is_the_slope_speed_of_that_vehicle(paper, mass, grade, f_roll, phi):
    top = TopSpeed(paper)
    alpha = math.atan(grade)
    expected = slope_speed(paper.with_mass(mass), alpha, f_roll, phi, n=400).v
    assert top(mass, alpha, f_roll, phi) == pytest.approx(expected, rel=1e-9)
