"""v0 and v1 stay reproducible: the simulator and the envs give 0.12.0's outputs bit for bit (``golden.py``)."""

import json

import numpy as np
import pytest
from golden import GOLDEN, env_cases, sim_cases


@pytest.fixture(scope="module")
def golden():
    return json.loads(GOLDEN.read_text())


def test_simulator_is_bitwise_0_12(golden):
    now = sim_cases()
    assert set(now) == set(golden["sim"])
    for name, case in golden["sim"].items():
        got = now[name]
        first = next((k for k, (a, b) in enumerate(zip(got["digests"], case["digests"], strict=True)) if a != b), None)
        if first is not None:
            dS = np.nanmax(np.abs(np.array(got["S"]) - np.array(case["S"])))
            pytest.fail(f"{name}: state differs from control period {first} on (final max |dS| = {dS:.3g})")
        np.testing.assert_array_equal(np.array(got["S"]), np.array(case["S"]), err_msg=name)
        np.testing.assert_array_equal(np.array(got["I"]), np.array(case["I"]), err_msg=name)


@pytest.mark.filterwarnings("ignore:.*out of date")
def test_envs_are_bitwise_0_12(golden):
    now = env_cases()
    assert set(now) == set(golden["env"])
    for name, digests in golden["env"].items():
        first = next((k for k, (a, b) in enumerate(zip(now[name], digests, strict=True)) if a != b), None)
        assert first is None, f"{name}: step {first} differs from 0.12.0"
