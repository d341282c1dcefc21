"""Matching and tractive characteristics against hand calculations and defining conditions."""

import math

import numpy as np
import pytest

from tcenv.analysis.matching import k0_for_stall_speed, match, match_point, stall_speed
from tcenv.analysis.tractive import (
    converter_curve,
    locked_curve,
    shift_speeds,
    slope_speed,
    tractive_curves,
)
from tcenv.config import load_preset
from tcenv.physics import vehicle as veh
from tcenv.physics.engine import LEIDERMAN_COEFFICIENTS
from tcenv.units import M_S_TO_KMH


@pytest.fixture(scope="module")
def paper():
    return load_preset("paper-14t").build()


def test_stall_matching_by_hand(paper):
    """At stall M_e(w) = w^2/K(0) with M_e = Pmax/wP (a + b w/wP - c w^2/wP^2): a quadratic in w."""
    e, conv = paper.engine, paper.converter
    a, b, c = LEIDERMAN_COEFFICIENTS["di-diesel"]
    s = e.p_max / e.omega_rated
    k = conv.stall_absorption  # K0 + 1 (eq. 18 as printed)
    # -(s c / wP^2 + 1/K) w^2 + (s b / wP) w + s a = 0
    roots = np.roots([-(s * c / e.omega_rated**2 + 1 / k), s * b / e.omega_rated, s * a])
    w_hand = float(max(r.real for r in roots if r.real > 0))
    assert stall_speed(e, conv) == pytest.approx(w_hand, rel=1e-9)


def test_match_point_balances_torques(paper):
    e, conv = paper.engine, paper.converter
    for wt in (50.0, 120.0, 200.0):
        wp = match_point(e, conv, wt)
        m_p, _ = conv.torques(wp, wt)
        assert float(e.full_load_torque(wp)) == pytest.approx(float(m_p), rel=1e-9)
    m = match(e, conv, [0.0, 100.0])
    assert m.efficiency[0] == 0.0
    assert m.p_in[1] == pytest.approx(m.m_p[1] * m.omega_p[1])


def test_preset_k0_puts_stall_at_design_fraction(paper):
    e = paper.engine
    k0 = k0_for_stall_speed(e, 0.8 * e.omega_rated)
    assert k0 == pytest.approx(paper.converter.k0, abs=0.01)  # the preset's derived value
    assert stall_speed(e, paper.converter) / e.omega_rated == pytest.approx(0.8, abs=2e-3)


def test_stall_tractive_force_in_first_gear(paper):
    """F(stall) = M_e(stall) * Kh0 * ig * i0 * eta / r."""
    e, gb, r = paper.engine, paper.gearbox, paper.body.wheel_radius
    c = converter_curve(paper, 1)
    w_s = stall_speed(e, paper.converter)
    f_hand = float(e.full_load_torque(w_s)) * 2.5 * 3.49 * 7.2 * gb.overall_efficiency(1) / r
    assert c.v[0] == 0.0
    assert c.force[0] == pytest.approx(f_hand, rel=1e-9)


def test_locked_force_is_full_load_curve_through_the_gears(paper):
    e, gb, r = paper.engine, paper.gearbox, paper.body.wheel_radius
    for g in (1, 4, 6):
        c = locked_curve(paper, g)
        ratio = gb.ratios[g - 1] * gb.final_drive
        np.testing.assert_allclose(c.v, c.engine_speed * r / ratio, rtol=1e-12)
        # at high idle the torque is zero to rounding (1e-13 N*m) and may flow back: atol covers that point
        np.testing.assert_allclose(c.force, e.full_load_torque(c.engine_speed) * ratio * gb.overall_efficiency(g) / r,
                                   rtol=1e-12, atol=1e-6)


def test_slope_speed_is_a_force_balance(paper):
    b = paper.body
    for grade in (0.0, 0.15, 0.35):
        alpha = math.atan(grade)
        s = slope_speed(paper, alpha, 0.015)
        c = (locked_curve if s.locked else converter_curve)(paper, s.gear, n=400)
        f = float(np.interp(s.v, c.v, c.force))
        load = veh.road_load(s.v, 0.015, b.mass, b.gravity, alpha, b.air_density, b.drag_area)
        assert f == pytest.approx(load, rel=2e-3)
    assert 90 < slope_speed(paper, 0.0, 0.015).v * M_S_TO_KMH < 115  # top speed near 100 km/h (docs/design.md)


def test_upshift_speeds_are_where_accelerations_cross(paper):
    sh = shift_speeds(paper, 0.0, 0.015)
    curves = {(c.gear, c.locked): c for c in tractive_curves(paper, 0.0, 0.015, n=400)}
    for g, v in enumerate(sh.upshift_v, start=1):
        if sh.upshift_at_range_end[g - 1]:
            continue
        lo, hi = curves[(g, True)], curves[(g + 1, True)]
        a_lo = float(np.interp(v, lo.v, lo.acceleration))
        a_hi = float(np.interp(v, hi.v, hi.acceleration))
        assert a_lo == pytest.approx(a_hi, abs=0.01 * max(abs(a_lo), 0.05))
    assert sh.lockup_v is not None and 0 < sh.lockup_v < sh.upshift_v[0]
    c1, l1 = curves[(1, False)], curves[(1, True)]
    a_c = float(np.interp(sh.lockup_v, c1.v, c1.acceleration))
    a_l = float(np.interp(sh.lockup_v, l1.v, l1.acceleration))
    assert a_c == pytest.approx(a_l, abs=0.02)


def test_mass_factor_by_hand(paper):
    b = paper.body
    ratio = 3.49 * 7.2
    m_eq = veh.equivalent_mass(b.mass, b.wheel_radius, b.wheel_inertia, 0.3, 2.6, ratio, True)
    assert m_eq == pytest.approx(14000 + (150 + (0.3 + 2.6) * ratio**2) / 0.55**2)
