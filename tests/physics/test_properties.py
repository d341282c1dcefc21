"""Property-based tests (hypothesis): what the physics guarantees for every valid converter, and config checks.

Converter properties (docs/design.md section 1, tcenv/physics/converter_formulas.py):

- efficiency ``eta = Kh * i`` stays in [0, 1] on 0 <= i <= 1 (output power never exceeds input power); the
  cubic's constructor bounds kh0 so that it holds up to i = 1;
- the torque ratio is never below the coupling line's ``c_cpl`` (eq. 13/14: ``Kh = max(branch, c_cpl)``);
- no region creates power: ``M_p*omega_p - M_t*omega_t >= 0`` (drive, overrun, counter-rotation);
- torques are continuous across the coupling point ``omega_t = omega_p`` (both tend to zero there);
- ``1/K(i)`` of eq. (18) falls monotonically in i: with ``u = 1 - i``, ``d/du [u/(K0' u + e^(1-u))] =
  e^(1-u) (1 + u) / (K0' u + e^(1-u))^2 > 0`` for any K0' (K0' = K0 or K0 - 1; the denominator is
  >= K0 (1-i) + 2i > 0 for K0 > 0 since e^i >= 1 + i);
- eq. (17) is an affinity law: scaling both speeds by s scales both torques by s^2 (i does not change).
"""

import copy
import math
import re

import numpy as np
import pytest
from hypothesis import given, reject, settings
from hypothesis import strategies as st

from tcenv.config import ConfigError, DrivelineConfig, load_preset
from tcenv.config.scenario import Scenario
from tcenv.physics.converter import CubicConverter, QuadraticConverter

FAST = settings(max_examples=100, deadline=None)
ABSORPTIONS = st.sampled_from(["paper", "paper_normalised"])


@st.composite
def quadratic_converters(draw):
    """Any QuadraticConverter the constructor accepts, with the peak at i1 >= 0.5."""
    i1 = draw(st.floats(0.5, 0.95))
    c_cpl = draw(st.floats(0.5, 1.0, exclude_min=True))
    eta1 = draw(st.floats(c_cpl * i1 + 1e-3, 0.99))  # eta1 > c_cpl*i1, else the coupling line hides the branch
    return QuadraticConverter(eta1, i1, draw(st.floats(0.5, 200.0)), draw(ABSORPTIONS), c_cpl)


@st.composite
def cubic_converters(draw, paper_ranges=False):
    """Any CubicConverter the constructor accepts (i1 >= 0.5), or one inside the paper's typical ranges.

    ``kh0 = K * eta1/i1`` with ``1 < K < 3``: the range in which i1 is the efficiency's maximum.
    Paper ranges: eta1 in 0.84..0.88, i1 in 0.80..0.86.
    """
    if paper_ranges:
        eta1, i1 = draw(st.floats(0.84, 0.88)), draw(st.floats(0.80, 0.86))
        c_cpl = draw(st.floats(0.5, min(1.0, eta1 / i1 - 1e-3), exclude_min=True))  # eta1 > c_cpl*i1
    else:
        i1 = draw(st.floats(0.5, 0.95))
        c_cpl = draw(st.floats(0.5, 1.0, exclude_min=True))
        eta1 = draw(st.floats(c_cpl * i1 + 1e-3, 0.99))
    kh0 = draw(st.floats(1.001, 2.999)) * eta1 / i1
    try:
        return CubicConverter(eta1, i1, kh0, draw(st.floats(0.5, 200.0)), draw(ABSORPTIONS), c_cpl)
    except ValueError:
        reject()  # outside what the constructor accepts (it bounds kh0 so that eta stays <= 1)


def valid_converters():
    return st.one_of(quadratic_converters(), cubic_converters())


# the converters for which eta <= 1 holds: the quadratic (its branch peaks at eta1 < 1) and the cubic in the
# paper's ranges. The cubic's largest value on [0, 1] is eta1 (at i1) or its value at i = 1, X = 1/i1:
# eta1 ((K-2) X^3 + (3-2K) X^2 + K X), which grows with K (d/dK = X (X-1)^2 >= 0), at K = 3 is
# eta1 ((X-1)^3 + 1), growing with X and eta1: at most 0.88 * (0.25^3 + 1) = 0.894 (eta1 0.88, i1 0.80).
# The coupling line c_cpl * i is at most 1.
def physical_converters():
    return st.one_of(quadratic_converters(), cubic_converters(paper_ranges=True))


SPEED_RATIO = st.floats(0.0, 1.0)
SPEED = st.floats(1.0, 300.0)  # rad/s


@FAST
@given(conv=physical_converters(), i=SPEED_RATIO)
def test_efficiency_is_between_0_and_1(conv, i):
    eta = float(conv.efficiency(i))
    assert 0.0 <= eta <= 1.0


@FAST
@given(conv=cubic_converters(), i=SPEED_RATIO)
def test_every_accepted_cubic_keeps_its_efficiency_below_1(conv, i):
    assert float(conv.efficiency(i)) <= 1.0 + 1e-12


def test_a_cubic_that_would_create_power_is_rejected():
    # (0.9, 0.6, 4.4): x = 1/0.6, eta_c(1) = kh0 i1 x (x-1)^2 + eta1 x^2 (3-2x) = 4.4*0.444 + 0.9*(-0.926) = 1.122
    with pytest.raises(ValueError, match=r"kh0 = 4\.4 is out of range.*at most 1 up to i = 1"):
        CubicConverter(0.9, 0.6, 4.4, 40.0)


@FAST
@given(conv=valid_converters(), i=SPEED_RATIO)
def test_torque_ratio_never_below_the_coupling_line(conv, i):
    assert float(conv.torque_ratio(i)) >= conv.c_cpl
    assert float(conv.efficiency(i)) >= conv.c_cpl * i * (1 - 1e-15)  # eta >= 0 too
    # the stall torque ratio: kh0 (cubic, eq. 16 at i = 0) or 2 eta1/i1 (quadratic, eq. 15)
    kh_stall = conv.kh0 if isinstance(conv, CubicConverter) else 2 * conv.eta1 / conv.i1
    assert conv.stall_torque_ratio == pytest.approx(max(kh_stall, conv.c_cpl), rel=1e-12)


@FAST
@given(conv=physical_converters(), w_p=SPEED, ratio=SPEED_RATIO)
def test_drive_never_creates_power(conv, w_p, ratio):
    """0 <= omega_t <= omega_p: both torques >= 0 and turbine power <= impeller power."""
    w_t = ratio * w_p
    m_p, m_t = (float(x) for x in conv.torques(w_p, w_t))
    assert m_p >= 0.0 and m_t >= 0.0
    assert m_t * w_t <= m_p * w_p * (1 + 1e-12)


@FAST
@given(conv=valid_converters(), w_p=st.floats(-100.0, 300.0), w_t=st.floats(-100.0, 300.0))
def test_overrun_and_counter_rotation_dissipate(conv, w_p, w_t):
    """Outside the drive region no torque ratio above 1 is involved, so this holds for every accepted converter.

    Overrun (omega_t > omega_p): M_p = M_t = -M with M >= 0, dissipation M (omega_t - omega_p) >= 0;
    counter-rotation (omega_t < 0 < omega_p): the turbine is driven backwards against a positive torque.
    """
    m_p, m_t = (float(x) for x in conv.torques(w_p, w_t))
    if 0.0 <= w_t <= w_p:  # the drive region: see test_drive_never_creates_power
        return
    assert m_p * w_p - m_t * w_t >= -1e-12 * (abs(m_p * w_p) + abs(m_t * w_t))


@FAST
@given(conv=valid_converters(), w_p=SPEED, slip=st.floats(1e-6, 2.0))
def test_overrun_is_a_reverse_coupling(conv, w_p, slip):
    """The vehicle drives the engine (omega_t = omega_p (1 + slip)): torque ratio 1 (docs/design.md section 1),
    both torques brake the turbine, and the converter dissipates M (omega_t - omega_p) > 0."""
    w_t = w_p * (1.0 + slip)
    m_p, m_t = (float(x) for x in conv.torques(w_p, w_t))
    assert m_p == m_t < 0.0
    assert m_p * w_p - m_t * w_t > 0.0


@FAST
@given(conv=valid_converters(), w=SPEED, rel=st.floats(1e-9, 1e-3))
def test_torques_are_continuous_across_the_coupling_point(conv, w, rel):
    """At omega_t = omega_p -/+ d both torques are O(d): they meet (at zero) from both sides.

    Drive, i = 1 - d/w: 1/K = (1-i)/(K0'(1-i) + e^i) with K0' = K0 or K0 - 1 >= -0.5 (K0 >= 0.5 here), so the
    denominator is >= e^i - 0.5 (1-i) >= 1/2 and M_p = w^2/K <= 2 w^2 (1-i) = 2 w d. Overrun, j = w/(w+d):
    M = (w+d)^2/K(j) <= 2 (w+d)^2 (1-j) = 2 (w+d) d. The turbine gets Kh <= max(1.25 kh0, 1) times that
    (the cubic's branch torque ratio is kh0 * g(x)/K with g = (K-2) x^2 + (3-2K) x + K, x = i/i1 in [0, 2]
    for i1 >= 0.5, 1 < K < 3: g/K peaks at 1 + (3-2K)^2/(4K(2-K)) < 1.25; the coupling line gives c_cpl <= 1).
    """
    d = rel * w
    kh_max = max(1.25 * conv.kh0, 1.0)
    for w_t in (w - d, w + d):
        m_p, m_t = (float(x) for x in conv.torques(w, w_t))
        assert abs(m_p) <= 2 * (w + d) * d
        assert abs(m_t) <= kh_max * 2 * (w + d) * d
    assert conv.torques(w, w) == (0.0, 0.0)


@FAST
@given(conv=valid_converters(), w_p=SPEED, d=st.floats(1e-9, 1.0))
def test_counter_rotation_holds_the_stall_values(conv, w_p, d):
    """A turbine turning backwards keeps the i = 0 torques, so they are continuous at omega_t = 0."""
    assert tuple(float(x) for x in conv.torques(w_p, -d)) == tuple(float(x) for x in conv.torques(w_p, 0.0))


@FAST
@given(conv=valid_converters(), a=SPEED_RATIO, b=SPEED_RATIO)
def test_absorption_rises_with_speed_ratio(conv, a, b):
    """1/K(i) falls with i (see the module docstring); K(0) = K0 + 1 ("paper") or K0 ("paper_normalised")."""
    lo, hi = min(a, b), max(a, b)
    inv_lo, inv_hi = float(conv.inverse_absorption(lo)), float(conv.inverse_absorption(hi))
    assert inv_lo >= inv_hi * (1 - 1e-12) and inv_hi >= 0.0  # 1e-12: rounding where hi - lo is an ulp
    k_stall = conv.k0 + 1.0 if conv.absorption_variant == "paper" else conv.k0
    assert float(conv.absorption(0.0)) == pytest.approx(k_stall, rel=1e-12)
    # at a fixed impeller speed the impeller torque therefore falls as the turbine catches up
    w = 200.0
    m_lo, m_hi = float(conv.torques(w, lo * w)[0]), float(conv.torques(w, hi * w)[0])
    assert m_lo >= m_hi * (1 - 1e-12)


@FAST
@given(conv=valid_converters(), w_p=st.floats(-100.0, 300.0), w_t=st.floats(-100.0, 300.0),
       s=st.floats(0.01, 100.0))
def test_torques_follow_the_affinity_law(conv, w_p, w_t, s):
    """M = omega^2 / K(i) with i = omega_t/omega_p: scaling both speeds by s scales the torques by s^2."""
    m_p, m_t = (float(x) for x in conv.torques(w_p, w_t))
    sp, st_ = (float(x) for x in conv.torques(s * w_p, s * w_t))
    # abs: where omega_t and omega_p differ by an ulp the scaled speeds may round to equal (torque 0)
    tol = 1e-12 * s * s * (w_p * w_p + w_t * w_t) + 1e-300
    assert sp == pytest.approx(s * s * m_p, rel=1e-9, abs=tol)
    assert st_ == pytest.approx(s * s * m_t, rel=1e-9, abs=tol)


# --- configuration: out-of-range values raise ConfigError naming the key as the preset file writes it ----------

# dotted key in the preset file -> (lowest, highest, lowest excluded, highest excluded): the ranges the
# configuration documents (tcenv/config/driveline.py); each is a physical or practical bound
BOUNDS = {
    "vehicle.mass_kg": (500.0, 200000.0, False, False),
    "vehicle.wheel_radius_m": (0.2, 2.0, False, False),
    "vehicle.air_density_kg_m3": (0.5, 1.5, False, False),
    "converter.eta1": (0.0, 1.0, True, True),  # an efficiency
    "converter.c_cpl": (0.5, 1.0, True, False),
    "gearbox.final_drive": (0.5, 40.0, False, False),
    "engine.idle_rpm": (200.0, 2000.0, False, False),
    "clutches.lockup_engage_s": (0.01, 5.0, False, False),
    "soils.road.adhesion": (0.0, 1.5, False, False),
}
RANGES = [(k, *b) for k, b in BOUNDS.items()]
IN_RANGE_FREE = ["vehicle.mass_kg", "vehicle.wheel_radius_m", "vehicle.air_density_kg_m3", "gearbox.final_drive",
                 "clutches.lockup_engage_s"]  # no cross-field check depends on these


def _out_of_range(lo, hi, lo_open, hi_open):
    below = st.floats(max_value=lo, exclude_max=not lo_open, allow_nan=False, allow_infinity=False)
    above = st.floats(min_value=hi, exclude_min=not hi_open, allow_nan=False, allow_infinity=False)
    return st.one_of(below, above, st.sampled_from([math.nan, math.inf, -math.inf]))


def _with(mapping, key, value):
    m = copy.deepcopy(mapping)
    *path, leaf = key.split(".")
    node = m
    for part in path:
        node = node[part]
    node[leaf] = value
    return m


PAPER = load_preset("paper-14t").to_mapping()


@pytest.mark.parametrize("key,lo,hi,lo_open,hi_open", RANGES)
@FAST
@given(data=st.data())
def test_out_of_range_values_raise_config_error_naming_the_key(key, lo, hi, lo_open, hi_open, data):
    value = data.draw(_out_of_range(lo, hi, lo_open, hi_open))
    with pytest.raises(ConfigError, match=re.escape(key)):
        DrivelineConfig.from_mapping(_with(PAPER, key, value))


@pytest.mark.parametrize("key", ["vehicle.mass_kg", "converter.c_cpl", "soils.soft.adhesion"])
@FAST
@given(value=st.one_of(st.text(max_size=5), st.booleans(), st.lists(st.floats(), max_size=2)))
def test_non_numbers_raise_config_error(key, value):
    with pytest.raises(ConfigError, match="must be a number"):
        DrivelineConfig.from_mapping(_with(PAPER, key, value))


@pytest.mark.parametrize("key", IN_RANGE_FREE)
@FAST
@given(data=st.data())
def test_in_range_values_are_kept(key, data):
    lo, hi, _, _ = BOUNDS[key]
    value = data.draw(st.floats(lo, hi))
    cfg = DrivelineConfig.from_mapping(_with(PAPER, key, value))
    section, leaf = key.split(".")
    assert getattr(getattr(cfg, section), leaf) == value


@FAST
@given(grade=st.one_of(st.floats(max_value=-30.0, exclude_max=True), st.floats(min_value=100.0, exclude_min=True),
                       st.just(math.nan)))
def test_scenario_grade_out_of_range_names_the_key(grade):
    with pytest.raises(ConfigError, match=re.escape("scenario.grade_pct")):
        Scenario(grade_pct=grade)


def test_property_strategies_cover_the_paper_converter():
    """The preset's converter (eta1 0.86, i1 0.83, kh0 2.5) lies inside the paper-range strategy."""
    conv = load_preset("paper-14t").build().converter
    assert 0.84 <= conv.eta1 <= 0.88 and 0.80 <= conv.i1 <= 0.86
    assert 1 < conv.kh0 * conv.i1 / conv.eta1 < 3
    assert np.all(conv.efficiency(np.linspace(0, 1, 101)) <= 1.0)
