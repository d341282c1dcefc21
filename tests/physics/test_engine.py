"""Diesel engine against hand calculations and the FMTV data file."""

import math

import numpy as np
import pytest

from tcenv.config import load_preset
from tcenv.physics.engine import LEIDERMAN_COEFFICIENTS, DieselEngine
from tcenv.units import RPM_TO_RAD_S

W_RATED = 2300 * RPM_TO_RAD_S
COMMON = dict(friction_speed=np.array([0.0, 700, 1500, 2300, 2800]) * RPM_TO_RAD_S,
              friction_torque=[0.0, 35, 50, 70, 85], omega_idle=700 * RPM_TO_RAD_S,
              idle_band=100 * RPM_TO_RAD_S, omega_stall=450 * RPM_TO_RAD_S, inertia=2.0,
              eta_indicated=0.44, lhv=42.7e6)


def leiderman(**kw):
    return DieselEngine.leiderman(195e3, W_RATED, 2530 * RPM_TO_RAD_S, **{**COMMON, **kw})


@pytest.mark.parametrize("name", sorted(LEIDERMAN_COEFFICIENTS))
def test_leiderman_sets_reach_rated_power(name):
    a, b, c = LEIDERMAN_COEFFICIENTS[name]
    assert a + b - c == pytest.approx(1.0, abs=1e-12)
    e = leiderman(coefficients=name)
    assert float(e.full_load_power(W_RATED)) == pytest.approx(195e3, rel=1e-12)


def test_leiderman_torque_peak_by_hand():
    a, b, c = LEIDERMAN_COEFFICIENTS["di-diesel"]
    e = leiderman()
    w_peak, m_peak = e.max_torque()
    # M ~ a + b x - c x^2 peaks at x = b / (2c) with value Pmax/wP * (a + b^2/(4c))
    assert w_peak == pytest.approx(b / (2 * c) * W_RATED, rel=2e-3)
    assert m_peak == pytest.approx(195e3 / W_RATED * (a + b * b / (4 * c)), rel=1e-6)
    x = 0.6
    assert float(e.full_load_torque(x * W_RATED)) == pytest.approx(195e3 / W_RATED * (a + b * x - c * x * x),
                                                                   rel=1e-12)


def test_governor_line_to_high_idle():
    e = leiderman()
    w_hi = 2530 * RPM_TO_RAD_S
    assert abs(float(e.full_load_torque(w_hi))) < 1e-9
    # effective torque falls linearly (friction is linear there) between rated and high idle
    w = np.linspace(W_RATED, w_hi, 7)
    m = e.full_load_torque(w)
    np.testing.assert_allclose(m, np.interp(w, [W_RATED, w_hi], [m[0], 0.0]), atol=1e-9)
    assert float(e.full_load_torque(w_hi * 1.05)) < 0  # beyond high idle only friction is left


def test_closed_throttle_brakes_with_friction_and_idle_governor_holds():
    e = leiderman()
    w = 1500 * RPM_TO_RAD_S
    assert float(e.torque(w, 0.0)) == pytest.approx(-50.0)
    # the idle governor gives full fuel one band below idle
    w_low = 600 * RPM_TO_RAD_S
    assert float(e.torque(w_low, 0.0)) == pytest.approx(float(e.full_load_torque(w_low)))
    # and a small positive torque just below idle (proportional band)
    w_mid = 650 * RPM_TO_RAD_S
    frac = 0.5
    expected = frac * float(e.fuelled_full_load_torque(w_mid)) - float(e.friction_torque(w_mid))
    assert float(e.torque(w_mid, 0.0)) == pytest.approx(expected)


def test_fuel_flow_by_hand():
    e = leiderman()
    m_fuelled = 195e3 / W_RATED + 70.0  # effective + friction at rated
    expected = m_fuelled * W_RATED / (0.44 * 42.7e6)
    assert float(e.fuel_rate(W_RATED, 1.0)) == pytest.approx(expected, rel=1e-12)
    assert 195 < float(e.bsfc_g_per_kwh(W_RATED)) < 230  # a plausible heavy Diesel at rated
    assert float(e.fuel_rate(1500 * RPM_TO_RAD_S, 0.0)) == 0.0  # overrun fuel cut


def test_fmtv_table_engine_is_map_plus_losses():
    e = load_preset("fmtv").build().engine
    # Chrono: effective torque = full-load map + losses map (shared/data/engine_chrono_fmtv.csv)
    assert float(e.full_load_torque(1000 * RPM_TO_RAD_S)) == pytest.approx(500 - 50)
    assert float(e.full_load_torque(2000 * RPM_TO_RAD_S)) == pytest.approx(725 - 70)
    assert float(e.friction_torque(3000 * RPM_TO_RAD_S)) == pytest.approx(90)
    assert 2400 * RPM_TO_RAD_S <= e.omega_high_idle < 2700 * RPM_TO_RAD_S
    assert e.omega_rated == pytest.approx(2400 * RPM_TO_RAD_S, rel=1e-3)


@pytest.mark.parametrize("kw,name", [
    (dict(coefficients=(0.5, 1.5, 1.2)), "coefficients"),
    (dict(coefficients="turbo"), "coefficients"),
    (dict(omega_idle=40.0), "omega_idle"),  # below the stall speed (47 rad/s)
    (dict(inertia=0.0), "inertia"),
    (dict(eta_indicated=1.2), "eta_indicated"),
    (dict(friction_torque=[0.0, -1, 50, 70, 85]), "friction_torque"),
    (dict(friction_speed=[1.0, 70, 150, 230, 280]), "friction_speed"),
])
def test_bad_engine_parameters(kw, name):
    with pytest.raises(ValueError, match=name):
        leiderman(**kw)


def test_high_idle_must_exceed_rated():
    with pytest.raises(ValueError, match="omega_high_idle"):
        DieselEngine.leiderman(195e3, W_RATED, W_RATED * 0.9, **COMMON)
    assert math.isfinite(leiderman().params.omega_cutoff)
