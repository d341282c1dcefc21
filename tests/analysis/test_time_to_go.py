"""The envelope's time to go against the tractive curves, a reference integral and its defining properties."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from tcenv.analysis.time_to_go import (
    MIN_ENVELOPE_ACCEL_M_S2,
    EnvelopeTimeToGo,
    lookup,
    lookup_one,
)
from tcenv.analysis.tractive import tractive_curves
from tcenv.config import load_preset
from tcenv.units import KMH_TO_M_S


@pytest.fixture(scope="module")
def paper():
    return load_preset("paper-14t").build()


@pytest.fixture(scope="module")
def ttg(paper):
    return EnvelopeTimeToGo(paper)


@pytest.mark.parametrize(("grade", "soil"), [(0.0, "road"), (0.08, "road"), (0.2, "soft")])
def test_envelope_is_the_best_steady_acceleration_of_the_tractive_curves(paper, ttg, grade, soil):
    """At the preset's own mass: the upper envelope of ``tractive_curves``' accelerations (an independent path)."""
    alpha, sl = math.atan(grade), paper.soil(soil)
    curves = tractive_curves(paper, alpha, sl.rolling_coefficient, n=400, adhesion=sl.adhesion)
    v = np.linspace(0.0, 20.0, 301)
    expected = np.full(v.shape, -np.inf)
    for c in curves:
        inside = (v >= c.v[0]) & (v <= c.v[-1])
        expected[inside] = np.maximum(expected[inside], np.interp(v[inside], c.v, c.acceleration))
    got = ttg.envelope_acceleration(v, paper.body.mass, alpha, sl.rolling_coefficient, sl.adhesion)
    # the curves' accelerations are interpolated between their 400 points, the envelope's forces: the
    # aero drag's curvature between points is all that differs
    np.testing.assert_allclose(got, np.maximum(expected, MIN_ENVELOPE_ACCEL_M_S2), atol=2e-4)


@pytest.mark.parametrize(("payload", "grade", "target_kmh"), [(0.0, 0.0, 60.0), (6000.0, 0.1, 25.0),
                                                              (8000.0, 0.35, 8.0)])
def test_tables_integrate_dv_over_the_envelope(paper, ttg, payload, grade, target_kmh):
    """``T(v)`` against scipy's adaptive quadrature of ``dv / a_env`` from ``v`` to the target."""
    mass, alpha, sl = paper.body.mass + payload, math.atan(grade), paper.soil("road")
    v_t = target_kmh * KMH_TO_M_S
    table = ttg.tables(np.array([mass]), np.array([alpha]), np.array([sl.rolling_coefficient]),
                       np.array([sl.adhesion]), np.array([v_t]))[0]

    def inv(v: float) -> float:
        return 1.0 / float(ttg.envelope_acceleration(np.array([v]), mass, alpha, sl.rolling_coefficient,
                                                     sl.adhesion)[0])

    for j in (0, 16, 40, 62):
        ref, _ = quad(inv, ttg.u[j] * v_t, v_t, limit=400, epsabs=1e-4, epsrel=1e-5)
        assert table[j] == pytest.approx(ref, rel=5e-3), j
    assert table[-1] == 0.0 and np.all(np.diff(table) < 0.0)


def test_time_to_go_grows_with_grade_payload_and_target(paper, ttg):
    sl = paper.soil("road")

    def t0(payload: float, grade: float, target_kmh: float) -> float:
        return float(ttg.tables(np.array([paper.body.mass + payload]), np.array([math.atan(grade)]),
                                np.array([sl.rolling_coefficient]), np.array([sl.adhesion]),
                                np.array([target_kmh * KMH_TO_M_S]))[0, 0])

    assert t0(0.0, 0.0, 40.0) < t0(0.0, 0.05, 40.0) < t0(4000.0, 0.05, 40.0)
    assert t0(0.0, 0.0, 40.0) < t0(0.0, 0.0, 60.0)


def test_lookup_interpolates_the_table_and_clips_to_it():
    tables = np.array([np.linspace(10.0, 0.0, 5), np.linspace(4.0, 0.0, 5) ** 2 / 4.0])
    v_t = np.array([8.0, 4.0])
    # grid points: u = 0, 0.25, ...; halfway between two points: their mean; below rest / above the target: clipped
    np.testing.assert_allclose(lookup(tables, np.array([2.0, 1.0]), v_t), [tables[0, 1], tables[1, 1]])
    np.testing.assert_allclose(lookup(tables, np.array([3.0, 0.5]), v_t),
                               [0.5 * (tables[0, 1] + tables[0, 2]), 0.5 * (tables[1, 0] + tables[1, 1])])
    np.testing.assert_allclose(lookup(tables, np.array([-1.0, 9.0]), v_t), [tables[0, 0], 0.0])
    for v in (-1.0, 0.0, 1.3, 2.0, 7.99, 8.0, 11.0):
        assert lookup_one(tables[0], v, 8.0) == pytest.approx(float(lookup(tables[:1], np.array([v]), v_t[:1])[0]))
