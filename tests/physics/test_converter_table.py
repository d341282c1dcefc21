"""Tabulated converters against the data files of shared/data and hand-computed unit bridges."""

import math

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from tcenv import units
from tcenv.paths import DATA_DIR
from tcenv.physics.converter import CubicConverter, TabulatedConverter, capacity_to_k, read_csv_table
from tcenv.physics.converter_fit import fit_models, minimal_data, model_errors
from tcenv.physics.interpolation import MonotoneCurve, pchip_slopes

FMTV = DATA_DIR / "tc_chrono_fmtv.csv"
LAMBDA = DATA_DIR / "tc_vehicleinterfaces_lambda.csv"


def test_fmtv_table_gives_k_equal_c_squared():
    _header, rows = read_csv_table(FMTV)
    conv = TabulatedConverter.from_csv(FMTV, torque_ratio_points=[[0, 2.17], [0.85, 1], [1, 1]],
                                       torque_ratio_interpolation="linear")
    i, c = rows[:, 0], rows[:, 1]
    np.testing.assert_allclose(conv.absorption(i[:-1]), c[:-1] ** 2, rtol=1e-12)
    # the torque ratio is linear between its three published points
    assert conv.torque_ratio(0.425) == pytest.approx((2.17 + 1.0) / 2, rel=1e-12)
    assert conv.torque_ratio(0.9) == pytest.approx(1.0)
    assert conv.stall_torque_ratio == pytest.approx(2.17)


def test_lambda_table_gives_design_k():
    conv = TabulatedConverter.from_csv(LAMBDA, diameter_m=0.43, density_kg_m3=860, gravity_m_s2=9.8)
    # by hand: M = rho*g*lambda*n^2*D^5, n in rpm -> K = omega^2/M
    k_hand = 1.0 / (860 * 9.8 * 6.23e-6 * 0.43**5 * (30 / math.pi) ** 2)
    assert conv.stall_absorption == pytest.approx(k_hand, rel=1e-12)
    assert 14.0 < conv.stall_absorption < 14.5  # docs/design.md: heavy converters have K0 of about 14..50
    # the table's own efficiency column agrees with eta = Kh*i (eq. 3) within its rounding
    _header, rows = read_csv_table(LAMBDA)
    i, kh, eff = rows[:, 0], rows[:, 1], rows[:, 2] / 100
    assert np.max(np.abs(conv.efficiency(i) - eff)) < 0.012
    np.testing.assert_allclose(conv.torque_ratio(i), kh, rtol=1e-12)


def test_lambda_convention_needs_its_parameters():
    with pytest.raises(ValueError, match="diameter_m"):
        TabulatedConverter.from_csv(LAMBDA)


@pytest.mark.parametrize("convention,to_k,from_k", [
    ("capacity_factor", units.capacity_factor_to_k, units.k_to_capacity_factor),
    ("sae_k_factor", units.sae_k_factor_to_k, units.k_to_sae_k_factor),
    ("mp1000", units.mp1000_to_k, units.k_to_mp1000),
])
def test_unit_bridges_round_trip(convention, to_k, from_k):
    k = np.array([14.2, 41.45, 48.47, 229.1])
    np.testing.assert_allclose(to_k(from_k(k)), k, rtol=1e-13)
    np.testing.assert_allclose(capacity_to_k(from_k(k), convention), k, rtol=1e-13)


def test_lambda_bridge_round_trips():
    k = np.array([14.2, 42.0, 100.0])
    lam = units.k_to_lambda(k, 0.43, 860, 9.8)
    np.testing.assert_allclose(units.lambda_to_k(lam, 0.43, 860, 9.8), k, rtol=1e-13)


def test_unit_bridges_by_hand():
    # SAE: C_SI = K_SAE*(pi/30)/sqrt(1.35582) (docs/design.md, section 5)
    assert math.sqrt(units.sae_k_factor_to_k(100.0)) == pytest.approx(100 * (math.pi / 30) / math.sqrt(1.35582),
                                                                      rel=1e-5)
    # MP1000: impeller torque at 1000 rpm; K = omega(1000 rpm)^2 / M
    assert units.mp1000_to_k(500.0) == pytest.approx((1000 * math.pi / 30) ** 2 / 500, rel=1e-12)
    # an impeller at 1000 rpm with K from MP1000 absorbs exactly MP1000
    c = TabulatedConverter([0, 1], [2, 1], [units.mp1000_to_k(500.0)] * 2, zero_torque_at_coupling=False)
    assert c.torques(1000 * math.pi / 30, 0.0)[0] == pytest.approx(500.0, rel=1e-12)
    assert units.rpm_to_rad_s(60.0) == pytest.approx(2 * math.pi)
    assert units.m_s_to_kmh(10.0) == pytest.approx(36.0)
    assert units.grade_percent_to_angle(100.0) == pytest.approx(math.pi / 4)
    assert units.angle_to_grade_percent(units.grade_percent_to_angle(35.0)) == pytest.approx(35.0)
    assert units.rad_s_to_rpm(units.rpm_to_rad_s(2300.0)) == pytest.approx(2300.0)
    assert units.kmh_to_m_s(units.m_s_to_kmh(7.0)) == pytest.approx(7.0)


def test_pchip_matches_scipy_and_is_monotone():
    _header, rows = read_csv_table(LAMBDA)
    x, y = rows[:, 0], rows[:, 3]
    ref = PchipInterpolator(x, y)
    np.testing.assert_allclose(pchip_slopes(x, y), ref.derivative()(x), rtol=1e-10, atol=1e-12)
    curve = MonotoneCurve(x, y)
    xf = np.linspace(0, 1, 2001)
    np.testing.assert_allclose(curve(xf), ref(xf), rtol=1e-10, atol=1e-12)
    # no overshoot: between two knots the value stays between the knot values
    k = np.clip(np.searchsorted(x, xf, side="right") - 1, 0, x.size - 2)
    lo, hi = np.minimum(y[k], y[k + 1]), np.maximum(y[k], y[k + 1])
    vals = curve(xf)
    assert np.all(vals >= lo - 1e-12) and np.all(vals <= hi + 1e-12)
    # clamped outside
    assert curve(-1.0) == y[0] and curve(2.0) == y[-1]


def test_minimal_data_fit_recovers_a_known_model():
    truth = CubicConverter(0.86, 0.83, 2.5, 41.45)
    i = np.linspace(0, 1, 2001)
    table = TabulatedConverter(i, truth.torque_ratio(i), np.minimum(truth.absorption(i), 1e9))
    md = minimal_data(table)
    assert md.eta1 == pytest.approx(0.86, abs=1e-5)
    assert md.i1 == pytest.approx(0.83, abs=2e-3)  # flat peak: i1 is ill-conditioned
    assert md.kh0 == pytest.approx(2.5, rel=1e-9)
    assert md.k0 == pytest.approx(42.45, rel=1e-9)  # the table's K(0) = K0 + 1 of the printed eq. (18)
    _quad, cubic = fit_models(table)
    err = model_errors(cubic, table, np.linspace(0, 0.95, 20))
    assert np.nanmax(np.abs(err.torque_ratio_rel)) < 2e-3


def test_minimal_data_on_measured_converter():
    conv = TabulatedConverter.from_csv(LAMBDA, diameter_m=0.43, density_kg_m3=860, gravity_m_s2=9.8)
    md = minimal_data(conv)
    # the peak of the converter branch (Kh > 1) lies between the table points 0.85..0.89
    assert 0.85 <= md.i1 <= 0.89
    assert 0.89 <= md.eta1 <= 0.91
    assert md.kh0 == pytest.approx(1.93)
