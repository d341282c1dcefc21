"""The tractive envelope against its defining conditions, hand-computed curves and a hand force balance."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tcenv.analysis.tractive import SteepestGrade, TopSpeed, envelope_schedule, slope_speed, tractive_curves
from tcenv.config import load_preset
from tcenv.physics import vehicle as veh
from tcenv.units import M_S_TO_KMH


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


def test_little_grip_takes_the_converters_lead_at_low_speed(paper):
    """With little grip every curve is capped (see the next test): the 1st-gear converter, which pulls
    hardest at stall, loses its lead at low speed."""
    free = envelope_schedule(paper, 0.0, 0.015)
    slippery = envelope_schedule(paper, 0.0, 0.015, adhesion=0.15)
    assert free.segments[0][1:] == (1, False)
    assert slippery.upshift_v[0] <= free.upshift_v[0]
    assert slippery.segments != free.segments


def test_adhesion_caps_the_wheel_force(paper):
    """Where the wheel force exceeds phi m g cos(alpha) the acceleration is that of the cap, else unchanged.

    10 % grade, phi = 0.15, the preset's 14 t: cos(atan 0.1) = 1/sqrt(1.01) = 0.995037190, so the cap is
    0.15 * 14000 * 9.81 * 0.995037190 = 20498.76 N (the cos matters: 102 N). The acceleration of a capped
    point is (cap - road load) / m_eq with road load f m g cos + m g sin + 0.5 rho CdA v^2 and
    m_eq = m + (J_w + (J_t [+ J_e + J_p when locked]) (ig i0)^2) / r^2, all from the preset's numbers.
    """
    grade, phi, f = 0.1, 0.15, 0.015
    alpha = math.atan(grade)
    m, g, r = 14000.0, 9.81, 0.55
    cos_a, sin_a = 1.0 / math.sqrt(1.0 + grade**2), grade / math.sqrt(1.0 + grade**2)
    cap = phi * m * g * cos_a
    assert cap == pytest.approx(20498.76, abs=0.01)
    ratios, i0 = (3.49, 1.86, 1.41, 1.00, 0.75, 0.65), 7.2
    free = tractive_curves(paper, alpha, f, n=160)
    capped = tractive_curves(paper, alpha, f, n=160, adhesion=phi)
    n_capped = n_free = 0
    for c0, c1 in zip(free, capped, strict=True):
        assert (c0.gear, c0.locked) == (c1.gear, c1.locked)
        np.testing.assert_array_equal(c1.force, c0.force)  # the cap acts on the pull, not on the curve itself
        ratio = ratios[c1.gear - 1] * i0
        j = 150.0 + (0.3 + (2.0 + 0.6 if c1.locked else 0.0)) * ratio**2  # wheels, turbine, engine + impeller
        m_eq = m + j / r**2
        load = f * m * g * cos_a + m * g * sin_a + 0.5 * 1.2 * 5.0 * c1.v**2
        binds = c1.force > cap
        np.testing.assert_allclose(c1.acceleration[binds] * m_eq + load[binds], cap, rtol=1e-9)
        np.testing.assert_array_equal(c1.acceleration[~binds], c0.acceleration[~binds])  # no change where it holds
        n_capped += int(binds.sum())
        n_free += int((~binds).sum())
    assert n_capped > 0 and n_free > 0  # both branches were exercised
    # the 1st-gear converter at stall pulls far more than the cap, 6th gear locked never reaches it
    curves = {(c.gear, c.locked): c for c in capped}
    assert curves[(1, False)].force[0] > 2 * cap and np.all(curves[(6, True)].force < cap)


def _governor_top_speed(mass, f_roll):
    """Top speed on level road in 6th gear, locked, with the engine on its governor line (m/s).

    Hand model from the preset's numbers (tcenv/presets/paper-14t.toml) and docs/design.md section 2:
    between rated speed w_r (2300 rpm) and high idle w_hi (2530 rpm) the fuelled torque falls linearly
    (all-speed governor) and the friction table is linear (its points 2300 and 2800 rpm bracket the
    range), so the effective torque is linear from Pmax/w_r (Leiderman with a + b - c = 1) at w_r to 0
    at w_hi: M(w) = Pmax/w_r * (w_hi - w)/(w_hi - w_r). Wheel force F = M ig i0 eta_g eta_0 / r at
    v = w r / (ig i0); steady speed where F = f m g + 0.5 rho CdA v^2 (level road: cos = 1, sin = 0).
    """
    w_r, w_hi = 2300.0 * math.pi / 30.0, 2530.0 * math.pi / 30.0
    p_max = 195e3
    ratio, eta, r = 0.65 * 7.2, 0.97 * 0.95, 0.55
    g, rho, cda = 9.81, 1.2, 5.0

    def surplus(w):
        force = p_max / w_r * (w_hi - w) / (w_hi - w_r) * ratio * eta / r
        v = w * r / ratio
        return force - (f_roll * mass * g + 0.5 * rho * cda * v * v)

    assert surplus(w_r) > 0.0 > surplus(w_hi)  # the crossing lies on the governor line
    w_top = brentq(surplus, w_r, w_hi, xtol=1e-13, rtol=1e-15)
    return w_top * r / ratio


@pytest.mark.parametrize("mass,f_roll,phi", [(14000.0, 0.015, None), (22000.0, 0.015, 0.8),
                                             (8000.0, 0.015, None), (14000.0, 0.02, 0.45)])
def test_top_speed_is_the_force_balance_in_top_gear(paper, mass, f_roll, phi):
    """TopSpeed and slope_speed on level road against the hand force balance of the locked 6th gear.

    No other curve can go faster: 5th gear ends at high idle, 2530 rpm * r / (0.75 * 7.2) = 26.98 m/s,
    below the 6th-gear crossing (checked); and with the converter working in 6th the turbine turns slower
    than the engine and, above the coupling point, gets c_cpl = 0.95 of the engine torque, which on the
    falling governor line is less than the locked engine gives at that speed. The grip (phi m g >= 35 kN)
    is far above the 6-7 kN the 6th gear pulls, so the cap does not bind.
    """
    v_hand = _governor_top_speed(mass, f_roll)
    assert v_hand > 2530.0 * math.pi / 30.0 * 0.55 / (0.75 * 7.2)
    # the curves are linear between grid points; on the governor line only the v^2 aero term is
    # curved, so the interpolation error is ~ rho CdA dv^2 / 8 / (dF/dv) ~ 1e-6 N / 2400 N/(m/s)
    assert TopSpeed(paper)(mass, 0.0, f_roll, phi) == pytest.approx(v_hand, rel=1e-6)
    s = slope_speed(paper.with_mass(mass), 0.0, f_roll, phi, n=400)
    assert (s.gear, s.locked, s.adhesion_limited) == (6, True, False)
    assert s.v == pytest.approx(v_hand, rel=1e-6)
    assert 90.0 < v_hand * M_S_TO_KMH < 115.0


@pytest.mark.parametrize("mass", [8000.0, 14000.0, 22000.0])
def test_no_top_speed_where_the_grip_cannot_hold_the_climb(paper, mass):
    """On soft soil up 25 %: phi cos(alpha) = 0.3 * 0.9701 = 0.2910 < f cos + sin = 0.0970 + 0.2425 = 0.3396,
    so even at rest the tyres cannot carry the climbing resistance, for any mass (all terms scale with m);
    with phi = 0.4 (0.3881 > 0.3396) the vehicle climbs, since the 1st-gear converter pulls more than 0.34 m g."""
    alpha = math.atan(0.25)
    top = TopSpeed(paper)
    assert top(mass, alpha, 0.1, 0.3) == 0.0
    assert slope_speed(paper.with_mass(mass), alpha, 0.1, 0.3, n=400).v == 0.0
    assert top(mass, alpha, 0.1, 0.4) > 0.0


@pytest.mark.parametrize(("soil", "payload"), [("road", 0.0), ("road", 6000.0), ("soft", 0.0), ("soft", 6000.0)])
@pytest.mark.parametrize("v_kmh", [12.0, 20.0, 40.0, 80.0])
def test_steepest_grade_is_where_the_top_speed_falls_to_the_speed(paper, soil, payload, v_kmh):
    """``SteepestGrade`` inverts ``TopSpeed`` (the highest crossing of force and road load, another path)."""
    sl, mass, v = paper.soil(soil), paper.body.mass + payload, v_kmh / M_S_TO_KMH
    alpha = SteepestGrade(paper)(mass, v, sl.rolling_coefficient, sl.adhesion)
    top = TopSpeed(paper)
    # a little gentler, the vehicle holds more than v; a little steeper, less (soft soil at 80 km/h: downhill)
    assert top(mass, alpha - 1e-4, sl.rolling_coefficient, sl.adhesion) > v > top(mass, alpha + 1e-4,
                                                                                  sl.rolling_coefficient, sl.adhesion)


def test_steepest_grade_by_hand_and_under_the_adhesion_limit(paper):
    """By hand: ``f*cos(a) + sin(a) = (F - F_aero)/(m*g)``; under a low adhesion ``phi``,
    ``(phi - f)*cos(a) - sin(a) = F_aero/(m*g)``."""
    sg, b, f = SteepestGrade(paper), paper.body, 0.015
    v = 3.0  # m/s: 1st gear, converter working
    force, mass = sg.force(v), b.mass
    aero = veh.aero_drag(b.air_density, b.drag_area, v)
    alpha = sg(mass, v, f)
    assert f * math.cos(alpha) + math.sin(alpha) == pytest.approx((force - aero) / (mass * b.gravity), rel=1e-12)
    phi = 0.2
    capped = sg(mass, v, f, phi)
    assert capped < alpha
    assert (phi - f) * math.cos(capped) - math.sin(capped) == pytest.approx(aero / (mass * b.gravity), abs=1e-12)
