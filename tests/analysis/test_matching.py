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


def _leiderman_torque_by_hand(w):
    """Full-load torque of the preset below rated speed: Pmax/wP * (a + b x - c x^2), x = w/wP (N*m).

    195 kW at 2300 rpm, direct-injection set (a, b, c) = (0.53, 1.56, 1.09) of docs/design.md section 2
    (tcenv/presets/paper-14t.toml); below rated speed the friction is inside the catalogue curve.
    """
    w_p = 2300.0 * math.pi / 30.0
    x = w / w_p
    return 195e3 / w_p * (0.53 + 1.56 * x - 1.09 * x * x)


def test_preset_k0_puts_stall_at_design_fraction(paper):
    """Defining condition of the stall: M_e(w_s) = w_s^2 / K(0), with w_s = 0.8 x rated and K(0) = K0 + 1.

    w_s = 0.8 * 2300 rpm = 1840 rpm = 192.68 rad/s; x = 0.8: M_e = 809.61 * (0.53 + 1.248 - 0.6976)
    = 809.61 * 1.0804 = 874.7 N*m; the preset's K0 = 41.45 gives K(0) = 42.45 (eq. 18 as printed,
    absorption "paper") and w_s^2/K(0) = 37126 / 42.45 = 874.6 N*m. K0 is written to 2 decimals, so the
    balance holds to 0.005/42.45 = 1.2e-4.
    """
    e, conv = paper.engine, paper.converter
    w_s = 0.8 * 2300.0 * math.pi / 30.0
    m_e = _leiderman_torque_by_hand(w_s)
    assert m_e == pytest.approx(874.7, abs=0.05)
    k0 = 41.45  # tcenv/presets/paper-14t.toml, converter.k0
    assert conv.k0 == k0 and conv.absorption_variant == "paper"
    assert w_s**2 / (k0 + 1.0) == pytest.approx(m_e, rel=2e-4)
    # the model's K(0) is K0 + 1, and the full-throttle stall lands at 0.8 x rated
    assert conv.stall_absorption == pytest.approx(k0 + 1.0, rel=1e-12)
    assert stall_speed(e, conv) / e.omega_rated == pytest.approx(0.8, abs=2e-3)


@pytest.mark.parametrize("fraction", [0.6, 0.7, 0.8, 0.9])
def test_k0_for_stall_speed_meets_the_stall_condition(paper, fraction):
    """k0_for_stall_speed's K0 satisfies M_e(w_s) = w_s^2/K(0): K(0) = K0 + 1 ("paper"), K0 ("paper_normalised")."""
    w_s = fraction * 2300.0 * math.pi / 30.0
    m_e = _leiderman_torque_by_hand(w_s)
    k0 = k0_for_stall_speed(paper.engine, w_s)
    assert w_s**2 / (k0 + 1.0) == pytest.approx(m_e, rel=1e-12)
    k0_n = k0_for_stall_speed(paper.engine, w_s, absorption="paper_normalised")
    assert w_s**2 / k0_n == pytest.approx(m_e, rel=1e-12)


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
