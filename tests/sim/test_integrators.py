"""The integrators: the adaptive one's settings, its steps, its located events; the fixed one as it was."""

import numpy as np
import pytest

from agents.baselines.paper import PaperPolicy
from tcenv.config.scenario import Scenario
from tcenv.sim import layout as L
from tcenv.sim.integrators import SLIP_REFINE
from tcenv.sim.run import accelerate
from tcenv.sim.simulator import Simulator


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"integrator": "rk4"}, "integrator = 'rk4' is unknown"),
    ({"integrator": "adaptive", "tolerance": 0.1}, "tolerance = 0.1 is out of range"),
    ({"integrator": "adaptive", "max_substep_s": 0.5}, "max_substep_s = 0.5 is out of range"),
    ({"integrator": "adaptive", "max_substep_s": 0.002, "substep_s": 0.005}, "max_substep_s = 0.002"),
])
def test_bad_settings_name_the_setting_and_its_range(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Simulator("paper-14t", **kwargs)


def test_adaptive_steps_are_fewer_and_end_with_the_control_period():
    sc = Scenario(target_speed_kmh=60.0)
    fixed = Simulator("paper-14t", n=1)
    adaptive = Simulator("paper-14t", n=1, integrator="adaptive")
    runs = [accelerate(PaperPolicy(), sc, sim=s) for s in (fixed, adaptive)]
    periods = [int(r.end_index[0]) for r in runs]
    # the fixed step is 20 sub-steps a period (a few more where a crossing cuts one)
    assert 20 * periods[0] <= fixed.I[0, L.I_SUBSTEPS] <= 21 * periods[0]
    assert adaptive.I[0, L.I_SUBSTEPS] < 0.4 * fixed.I[0, L.I_SUBSTEPS]
    # every control period ends where it should, whatever the steps inside it
    t = runs[1].trace["time"][:, 0]
    np.testing.assert_allclose(t, 0.1 * np.arange(t.size), atol=1e-9)


def test_a_link_sticks_with_its_slip_refined_away():
    """Each lock-up engagement of the paper schedule: once stuck, engine and turbine turn together."""
    sim = Simulator("paper-14t", n=1, integrator="adaptive")
    sim.reset(Scenario(target_speed_kmh=80.0))
    policy = PaperPolicy()
    policy.reset(sim)
    locked = 0
    for _ in range(400):
        sim.advance(policy.act(sim.readout()), 0.1)
        if sim.I[0, L.I_STUCK + L.L_LU] == 1 and sim.S[0, L.S_LUF] > 0:
            locked += 1
            assert abs(sim.S[0, L.S_WE] - sim.S[0, L.S_WT]) <= 10 * SLIP_REFINE
    assert locked > 100


def test_a_breakaway_is_located_within_the_step():
    """The lock-up released at full throttle: it slips once its falling capacity is below what it carries.

    Where inside the 0.1 s step that happens decides the engine's speed-up and the clutch's loss; the
    adaptive integrator (a step or two for the period) places it as the 0.2 ms fixed step does.
    """
    sc = Scenario(start_speed_kmh=30.0, start_gear=2, target_speed_kmh=100.0)
    out = {}
    for label, kw in (("fine", {"substep_s": 0.0002}), ("adaptive", {"integrator": "adaptive"})):
        sim = Simulator("paper-14t", n=1, **kw)
        sim.reset(sc, lockup=True)
        for _ in range(5):
            sim.advance([2, 1, 1.0], 0.1)
        sim.advance([2, 0, 1.0], 0.1)
        out[label] = (sim.S[0, L.S_WE], sim.S[0, L.S_L_LU], sim.I[0, L.I_SUBSTEPS])
    (we_f, loss_f, _), (we_a, loss_a, steps_a) = out["fine"], out["adaptive"]
    assert loss_f > 1.0 and abs(we_a - we_f) < 0.05 and abs(loss_a / loss_f - 1.0) < 0.1
    assert steps_a < 60  # 6 periods
