"""Converter models against their defining conditions (paper eq. 4-7), docs/design.md checks and data."""

import math

import numpy as np
import pytest

from tcenv.physics import converter_formulas as cf
from tcenv.physics.converter import CubicConverter, QuadraticConverter, TabulatedConverter

ETA1, I1, KH0, K0 = 0.86, 0.83, 2.5, 41.45


def complex_step(f, x, h=1e-30):
    """Derivative to machine precision (independent of the code's own differencing)."""
    return (f(complex(x, h))).imag / h


@pytest.mark.parametrize("eta1,i1,kh0", [(0.86, 0.83, 2.5), (0.84, 0.80, 1.2), (0.88, 0.86, 3.0), (0.9, 0.6, 2.0)])
def test_cubic_defining_conditions(eta1, i1, kh0):
    f = lambda i: cf.efficiency_cubic(i, eta1, i1, kh0)  # noqa: E731
    assert abs(f(0.0)) <= 1e-12  # (4) eta(0) = 0
    assert abs(f(i1) - eta1) <= 1e-12  # (5) eta(i1) = eta1
    assert abs(complex_step(f, i1)) <= 1e-12  # (6) eta'(i1) = 0
    # (7) Kh0 = lim eta/i = eta'(0) since eta(0) = 0; and the division-free torque ratio at 0
    assert abs(complex_step(f, 0.0) - kh0) <= 1e-12
    assert abs(cf.torque_ratio_cubic(0.0, eta1, i1, kh0) - kh0) <= 1e-12
    # the torque ratio is eta/i wherever i > 0
    i = np.linspace(0.01, 1.0, 50)
    np.testing.assert_allclose(cf.torque_ratio_cubic(i, eta1, i1, kh0) * i, f(i), rtol=0, atol=1e-12)


@pytest.mark.parametrize("eta1,i1", [(0.86, 0.83), (0.84, 0.80), (0.88, 0.86)])
def test_quadratic_defining_conditions(eta1, i1):
    f = lambda i: cf.efficiency_quadratic(i, eta1, i1)  # noqa: E731
    assert abs(f(0.0)) <= 1e-12
    assert abs(f(i1) - eta1) <= 1e-12
    assert abs(complex_step(f, i1)) <= 1e-12
    # it cannot honour a catalogue Kh0: its stall torque ratio is 2*eta1/i1 (docs/design.md)
    assert abs(QuadraticConverter(eta1, i1, K0).stall_torque_ratio - 2 * eta1 / i1) <= 1e-12


def test_printed_cubic_violates_its_own_conditions():
    f = lambda i: cf.efficiency_cubic_as_printed(i, ETA1, I1, KH0)  # noqa: E731
    assert abs(f(I1) - ETA1) > 0.1  # breaks (5)
    assert abs(complex_step(f, 0.0) - KH0) > 0.1  # breaks (7)
    assert abs(complex_step(f, I1)) > 0.1  # and i1 is no stationary point


def test_cubic_validity_bound_is_where_i1_stops_being_a_maximum():
    lo, hi = ETA1 / I1, 3 * ETA1 / I1
    # second derivative at i1 of the cubic: negative (a maximum) only below 3*eta1/i1
    d2 = lambda kh0: 2 * (3 * ETA1 - 2 * kh0 * I1) / I1**2 + 6 * (kh0 * I1 - 2 * ETA1) / I1**2  # noqa: E731
    assert d2(hi - 1e-6) < 0 < d2(hi + 1e-6)
    with pytest.raises(ValueError, match="kh0"):
        CubicConverter(ETA1, I1, hi, K0)
    with pytest.raises(ValueError, match="kh0"):
        CubicConverter(ETA1, I1, hi + 0.5, K0)
    with pytest.raises(ValueError, match="kh0"):
        CubicConverter(ETA1, I1, lo, K0)
    CubicConverter(ETA1, I1, hi - 1e-6, K0)


@pytest.mark.parametrize("model", [QuadraticConverter(ETA1, I1, K0), CubicConverter(ETA1, I1, KH0, K0)])
def test_coupling_line_and_torque_ratio(model):
    i = np.linspace(0.0, 1.0, 1001)
    eta = model.efficiency(i)
    np.testing.assert_allclose(eta, np.maximum(model.branch_efficiency(i), 0.95 * i), atol=1e-12)
    assert model.efficiency(1.0) == pytest.approx(0.95)
    np.testing.assert_allclose(model.torque_ratio(i[1:]) * i[1:], eta[1:], atol=1e-12)  # eq. (3)
    # the branch meets the coupling line above i1
    ic = model.coupling_crossing()
    assert I1 < ic < 1.0
    assert float(model.branch_efficiency(ic)) == pytest.approx(0.95 * ic, abs=1e-9)


def test_absorption_variants_and_design_check():
    # docs/design.md: FMTV K0 = 6.962^2 = 48.5, model K(0.8) = 59.6, data 7.689^2 = 59.1
    k0 = 6.962**2
    paper = CubicConverter(ETA1, I1, KH0, k0, absorption="paper")
    norm = CubicConverter(ETA1, I1, KH0, k0, absorption="paper_normalised")
    assert paper.absorption(0.0) == pytest.approx(k0 + 1.0, rel=1e-12)  # as printed: K0 + e^0/1
    assert norm.absorption(0.0) == pytest.approx(k0, rel=1e-12)
    assert paper.absorption(0.8) == pytest.approx(k0 + math.exp(0.8) / 0.2, rel=1e-12)
    assert float(paper.absorption(0.8)) == pytest.approx(59.6, abs=0.05)
    assert abs(float(paper.absorption(0.8)) / 7.689**2 - 1) < 0.01


def test_absorption_has_no_division_by_zero_at_coupling():
    c = CubicConverter(ETA1, I1, KH0, K0)
    assert c.inverse_absorption(1.0) == 0.0
    assert np.isinf(c.absorption(1.0))
    near = c.absorption(1 - 1e-12)
    assert np.isfinite(near) and near > 1e11
    m_p, m_t = c.torques(200.0, 200.0)
    assert m_p == 0.0 and m_t == 0.0


@pytest.mark.parametrize("conv", [
    CubicConverter(ETA1, I1, KH0, K0),
    QuadraticConverter(ETA1, I1, K0, "paper_normalised"),
    TabulatedConverter([0, 0.5, 0.85, 1.0], [2.2, 1.5, 1.0, 1.0], [40, 42, 60, 200]),
])
def test_torques_all_regions_continuous_and_dissipative(conv):
    def max_jump(n):
        w = np.linspace(-50.0, 300.0, n)
        wp, wt = np.meshgrid(w, w, indexing="ij")
        m_p, m_t = conv.torques(wp, wt)
        assert np.all(np.isfinite(m_p)) and np.all(np.isfinite(m_t))
        return max(np.max(np.abs(np.diff(m, axis=ax))) for m in (m_p, m_t) for ax in (0, 1)), wp, wt, m_p, m_t

    # continuous (Lipschitz) torques: the largest step between grid neighbours shrinks with the
    # grid spacing; a jump anywhere (region boundaries i = 0, i = 1, omega = 0) would not shrink
    coarse, *_ = max_jump(141)
    fine, wp, wt, m_p, m_t = max_jump(561)
    assert fine < 0.35 * coarse
    scale = np.max(np.abs(m_p))
    # the converter never creates power: input power minus output power >= 0
    loss = m_p * wp - m_t * wt
    assert np.min(loss) >= -1e-9 * scale * 300
    # overrun: the turbine drives the impeller with torque ratio 1
    mp, mt = conv.torques(150.0, 200.0)
    assert mp < 0 and mp == mt
    # counter-rotation holds the stall values
    assert conv.torques(200.0, -30.0)[1] == pytest.approx(conv.torques(200.0, 0.0)[1])
    # a stopped impeller with a stopped or backward turbine: no torque
    assert conv.torques(0.0, 0.0) == (0.0, 0.0)
    assert conv.torques(0.0, -10.0) == (0.0, 0.0)


def test_drive_torques_follow_eq_17():
    c = CubicConverter(ETA1, I1, KH0, K0)
    wp, wt = 200.0, 120.0
    i = wt / wp
    k = K0 + math.exp(i) / (1 - i)  # eq. (18) as printed
    m_p, m_t = c.torques(wp, wt)
    assert m_p == pytest.approx(wp**2 / k, rel=1e-12)
    assert m_t == pytest.approx(m_p * cf.torque_ratio_cubic(i, ETA1, I1, KH0), rel=1e-12)


BAD = [
    (lambda: QuadraticConverter(0.0, 0.83, 40), "eta1"),
    (lambda: QuadraticConverter(1.0, 0.83, 40), "eta1"),
    (lambda: QuadraticConverter(-0.5, 0.83, 40), "eta1"),
    (lambda: QuadraticConverter(0.86, 0.0, 40), "i1"),
    (lambda: QuadraticConverter(0.86, 1.0, 40), "i1"),
    (lambda: QuadraticConverter(0.86, 1.2, 40), "i1"),
    (lambda: QuadraticConverter(0.86, 0.83, 0.0), "k0"),
    (lambda: QuadraticConverter(0.86, 0.83, -3.0), "k0"),
    (lambda: QuadraticConverter(0.70, 0.83, 40), "eta1"),  # eta1 < c_cpl*i1: coupling line hides the branch
    (lambda: QuadraticConverter(0.86, 0.83, 40, absorption="papr"), "absorption"),
    (lambda: QuadraticConverter(0.86, 0.83, 40, c_cpl=0.0), "c_cpl"),
    (lambda: QuadraticConverter(0.86, 0.83, 40, c_cpl=1.2), "c_cpl"),
    (lambda: QuadraticConverter(float("nan"), 0.83, 40), "eta1"),
    (lambda: QuadraticConverter(0.86, 0.83, float("inf")), "k0"),
    (lambda: CubicConverter(0.86, 0.83, 3.2, 40), "kh0"),
    (lambda: CubicConverter(0.86, 0.83, 1.0, 40), "kh0"),
    (lambda: CubicConverter(0.86, 0.83, "x", 40), "kh0"),
    (lambda: CubicConverter(0.86, 0.92, 1.5, 40), "eta1"),  # 0.95*0.92 > 0.86
    (lambda: TabulatedConverter([0, 0.5], [2, 1], [40, -1]), "absorption_k"),
    (lambda: TabulatedConverter([0, 0.5], [2, 0], [40, 41]), "torque_ratio"),
    (lambda: TabulatedConverter([0, 1.5], [2, 1], [40, 41]), "speed_ratio"),
    (lambda: TabulatedConverter([0.5, 0.2], [2, 1], [40, 41]), "strictly increasing"),
    (lambda: TabulatedConverter([0.0], [2], [40]), "at least 2"),
]


@pytest.mark.parametrize("make,name", BAD)
def test_bad_parameters_name_parameter_and_range(make, name):
    with pytest.raises(ValueError) as exc:
        make()
    msg = str(exc.value)
    assert name in msg
    assert any(word in msg for word in ("allowed", "at least", "must", "strictly"))
