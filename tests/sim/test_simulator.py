"""Simulator behaviour: batching, determinism, shifts, and extreme or bad inputs."""

import numpy as np
import pytest

from agents.baselines.paper import PaperPolicy
from tcenv.config.scenario import Scenario
from tcenv.sim import layout as L
from tcenv.sim.run import accelerate
from tcenv.sim.simulator import CommandError, Simulator
from tcenv.units import M_S_TO_KMH


def finite_state(sim):
    """Every state value finite (the target time is NaN by design until the target is reached)."""
    cols = [c for c in range(L.NS) if c != L.S_T_TARGET]
    return bool(np.all(np.isfinite(sim.S[:, cols])))


SCENARIOS = [
    Scenario(target_speed_kmh=60.0),
    Scenario(grade_pct=12.0, target_speed_kmh=25.0),
    Scenario(soil="soft", target_speed_kmh=30.0),
    Scenario(start_speed_kmh=25.0, start_gear=2, target_speed_kmh=80.0),
    Scenario(payload_kg=8000.0, grade_pct=5.0, target_speed_kmh=40.0),
]


@pytest.mark.parametrize("integrator", ["fixed", "adaptive"])
@pytest.mark.parametrize("parallel", [False, True])
def test_batched_run_equals_single_runs_bitwise(parallel, integrator):
    sim = Simulator("paper-14t", n=len(SCENARIOS), parallel=parallel, integrator=integrator)
    batched = accelerate(PaperPolicy(), SCENARIOS, sim=sim)
    for k, sc in enumerate(SCENARIOS):
        single = accelerate(PaperPolicy(), sc, integrator=integrator)
        steps = single.trace["time"].shape[0]
        for name in ("time", "speed", "engine_speed", "turbine_speed", "gear", "fuel"):
            np.testing.assert_array_equal(batched.trace[name][:steps, k], single.trace[name][:, 0], err_msg=name)
        np.testing.assert_array_equal(batched.target_time[k], single.target_time[0])  # NaN-equal


@pytest.mark.parametrize("integrator", ["fixed", "adaptive"])
def test_deterministic(integrator):
    a = accelerate(PaperPolicy(), SCENARIOS[1], integrator=integrator)
    b = accelerate(PaperPolicy(), SCENARIOS[1], integrator=integrator)
    np.testing.assert_array_equal(a.trace["engine_speed"], b.trace["engine_speed"])


def test_no_speed_jumps_through_shifts_and_lockup():
    sim = Simulator("paper-14t", n=1)
    sim.reset(Scenario(target_speed_kmh=80.0))
    policy = PaperPolicy()
    policy.reset(sim)
    h = sim.substep_s
    prev = sim.S[0, L.S_WE:L.S_WV + 1].copy()
    worst = 0.0
    inertia = np.array([sim.P[L.P_J_E], sim.P[L.P_J_T], sim.P[L.P_J_W], sim.X[0, L.X_MASS] * sim.P[L.P_R] ** 2])
    # the largest torque any node can see: all clutch capacities plus the engine and converter
    bound = (sim.P[L.P_LU_CAP] + 2 * sim.P[L.P_SH_CAP] + 5000.0) * 30.0
    for _ in range(int(30 / h)):
        sim.advance(policy.act(sim.readout()), h)
        now = sim.S[0, L.S_WE:L.S_WV + 1].copy()
        worst = max(worst, float(np.max(np.abs(now - prev) * inertia / h)))
        prev = now
    assert sim.readout().shifts[0] >= 4
    assert worst < bound


def test_gear_command_during_shift_is_queued():
    sim = Simulator("paper-14t", n=1)
    sim.reset(Scenario(start_speed_kmh=30.0, start_gear=2), lockup=True)
    sim.advance([3, 1, 1.0], 0.05)  # starts 2 -> 3
    assert sim.readout().shifting[0]
    sim.advance([4, 1, 1.0], 0.05)  # arrives during the shift: held
    ro = sim.readout()
    assert ro.queued[0] == 1 and ro.target_gear[0] == 3
    for _ in range(30):
        sim.advance([4, 1, 1.0], 0.1)
    ro = sim.readout()
    assert ro.gear[0] == 4 and ro.shifts[0] == 2


def test_downshift_that_would_overspeed_is_rejected():
    sim = Simulator("paper-14t", n=1)
    sim.reset(Scenario(start_speed_kmh=80.0, start_gear=5, target_speed_kmh=100.0), lockup=True)
    sim.advance([1, 1, 1.0], 0.1)
    ro = sim.readout()
    assert ro.rejected[0] == 1 and ro.gear[0] == 5 and not ro.shifting[0]
    assert ro.engine_rpm[0] < 2800


def test_lockup_at_standstill_stalls():
    sim = Simulator("paper-14t", n=1)
    sim.reset(Scenario())
    for _ in range(20):
        sim.advance([1, 1, 0.3], 0.1)
    ro = sim.readout()
    assert ro.stalled[0]
    assert finite_state(sim)
    frozen = sim.S.copy()
    sim.advance([1, 1, 1.0], 0.1)  # a stalled vehicle stays as it is
    np.testing.assert_array_equal(sim.S, frozen)


def test_top_gear_from_rest_and_steep_grade_and_no_adhesion():
    sim = Simulator("paper-14t", n=3)
    sim.reset([Scenario(), Scenario(grade_pct=60.0), Scenario(adhesion_scale=0.0)])
    u = np.array([[6, 0, 1.0], [1, 0, 1.0], [1, 0, 1.0]])
    v_min = np.zeros(3)
    for _ in range(200):
        sim.advance(u, 0.1)
        v_min = np.minimum(v_min, sim.readout().speed)
    ro = sim.readout()
    assert finite_state(sim)
    assert ro.speed[0] > 5.0 / M_S_TO_KMH  # 6th gear pulls away through the converter
    assert np.all(v_min >= 0.0)  # never rolls back, not even on 60 %
    assert ro.speed[2] == 0.0 and ro.wheel_speed[2] > 1.0  # no adhesion: the wheels spin, the vehicle stands


@pytest.mark.parametrize("bad,match", [
    ([np.nan, 0, 1], "NaN"),
    ([7, 0, 1], "gear"),
    ([0, 0, 1], "gear"),
    ([2.5, 0, 1], "gear"),
    ([1, 0.5, 1], "lock-up"),
    ([1, 0, 1.2], "throttle"),
    ([1, 0, -0.1], "throttle"),
    ([[1, 0, 1], [1, 0, 1]], "shape"),
])
def test_bad_commands_raise_clear_errors(bad, match):
    sim = Simulator("paper-14t", n=1)
    with pytest.raises(CommandError, match=match):
        sim.advance(bad, 0.1)


def test_bad_set_up_raises():
    with pytest.raises(ValueError, match="substep_s"):
        Simulator("paper-14t", substep_s=0.05)
    with pytest.raises(ValueError, match="n = 0"):
        Simulator("paper-14t", n=0)
    sim = Simulator("paper-14t")
    with pytest.raises(ValueError, match="duration"):
        sim.advance([1, 0, 1], float("nan"))
    with pytest.raises(ValueError, match="start_gear"):
        sim.reset(Scenario(start_speed_kmh=80.0, start_gear=1, target_speed_kmh=100.0))


@pytest.mark.parametrize("integrator", ["fixed", "adaptive"])
def test_random_commands_never_give_nan(integrator):
    rng = np.random.default_rng(0)
    n = 16
    sim = Simulator("paper-14t", n=n, integrator=integrator)
    scen = [Scenario(grade_pct=float(rng.uniform(-10, 40)), soil=str(rng.choice(["road", "soft"])),
                     payload_kg=float(rng.uniform(0, 8000))) for _ in range(n)]
    sim.reset(scen)
    for _ in range(300):
        u = np.column_stack([rng.integers(1, 7, n), rng.integers(0, 2, n), rng.uniform(0, 1, n)])
        sim.advance(u, 0.1)
        assert finite_state(sim)
    assert np.all(np.abs(sim.energy_audit()["residual_relative"]) < 5e-3)
