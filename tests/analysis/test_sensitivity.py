"""The paper's sensitivity study on the measured TC_lambda converter."""

import numpy as np
import pytest

from tcenv.analysis.matching import stall_speed
from tcenv.analysis.sensitivity import (
    error_table_markdown,
    lambda_reference_converter,
    scaled_to_engine,
    sensitivity,
    slope_table_markdown,
)
from tcenv.config import load_preset


@pytest.fixture(scope="module")
def paper():
    return load_preset("paper-14t").build()


def test_scaling_matches_the_preset_stall_speed(paper):
    actual = scaled_to_engine(lambda_reference_converter(), paper)
    assert stall_speed(paper.engine, actual) == pytest.approx(stall_speed(paper.engine, paper.converter), rel=1e-6)
    # a size change scales K, not the torque ratio
    i = np.linspace(0, 1, 11)
    np.testing.assert_allclose(actual.torque_ratio(i), lambda_reference_converter().torque_ratio(i))


def test_sensitivity_tables(paper):
    res = sensitivity(paper, grades_pct=(15, 30, 35, 40))
    # the cubic honours the stall torque ratio; the quadratic cannot (2*eta1/i1 = 2.09 vs 1.93)
    assert abs(res.errors_cubic.torque_ratio_rel[0]) < 1e-12
    assert res.errors_quadratic.torque_ratio_rel[0] == pytest.approx(2 * res.eta1 / res.i1 / 1.93 - 1, rel=1e-9)
    # on steep grades the converter is in use and the model error shows in the slope speed
    steep = [r for r in res.slope if r.grade_pct >= 30]
    assert all(not r.locked and r.gear == 1 for r in steep)
    assert all(r.actual_kmh > 0 for r in res.slope)
    assert "| 0.50 |" in error_table_markdown(res)
    assert "| 35 |" in slope_table_markdown(res)
