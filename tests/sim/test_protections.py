"""The TCU protections: no command sequence stalls the engine where the converter can hold the vehicle.

Named adversarial command sequences and 10^5 random steps over randomised scenarios (grades to 40 %,
soft soil, payloads). Every test also runs without the protections where that stalls the engine, so
that a protection that does nothing fails here.
"""

import math

import numpy as np
import pytest

from tcenv.analysis.tractive import converter_curve, holds_on_grade
from tcenv.config.scenario import Scenario
from tcenv.envs.vector import AccelerationVectorEnv
from tcenv.sim import layout as L
from tcenv.sim.simulator import Simulator

SCENARIOS = [Scenario(name="flat"), Scenario(name="grade20", grade_pct=20.0),
             Scenario(name="soft40-laden", grade_pct=40.0, soil="soft", payload_kg=8000.0),
             Scenario(name="rolling", start_speed_kmh=20.0, start_gear=2)]
STEPS = 150  # control periods of 0.1 s


def lockup_at_standstill(k, sim):
    return [1, 1, 0.0 if k < 20 else 1.0]


def top_gear_lockup_from_rest(k, sim):
    return [6, 1, 1.0]


def lockup_during_every_shift(k, sim):
    return [1 + (k // 8) % 6, 1, 1.0]  # a new gear every 0.8 s, the lock-up held throughout


def alternating_extreme_gears(k, sim):
    return [1 if k % 2 else 6, 1, 1.0]


def zero_throttle_lockup_on_climb(k, sim):
    # full throttle, lock-up and an upshift once moving, then the throttle closes with the lock-up held
    return [2, 1, 1.0] if k < 60 else [2, 1, 0.0]


SEQUENCES = [lockup_at_standstill, top_gear_lockup_from_rest, lockup_during_every_shift,
             alternating_extreme_gears, zero_throttle_lockup_on_climb]


def run(sequence, protections):
    sim = Simulator("paper-14t", n=len(SCENARIOS), protections=protections)
    sim.reset(SCENARIOS)
    for k in range(STEPS):
        sim.advance(np.array([sequence(k, sim)] * len(SCENARIOS), dtype=float), 0.1)
    return sim


def test_the_scenarios_are_holdable():
    d = Simulator("paper-14t").driveline
    for sc in SCENARIOS:
        soil = d.soil(sc.soil)
        assert holds_on_grade(d, d.body.mass + sc.payload_kg, math.atan(sc.grade_pct / 100), soil.adhesion)


def test_holds_on_grade_against_a_hand_calculation():
    # the converter's stall force is ~92 kN at the wheels (converter_curve at v = 0)
    d = Simulator("paper-14t").driveline
    m = d.body.mass
    assert holds_on_grade(d, m, math.atan(0.4))
    assert not holds_on_grade(d, 40 * m, math.atan(0.4))  # forty times the mass cannot be held on 40 %
    # the stall force holds 14 t on any slope (92 kN > m*g = 137 kN * sin(alpha) needs alpha < 42 deg)
    assert holds_on_grade(d, m, math.radians(41.0)) and not holds_on_grade(d, m, math.radians(43.0))
    # soft soil's adhesion (0.45) caps the force: 22 t on 60 % slip before the converter's force is used
    assert not holds_on_grade(d, m + 8000.0, math.atan(0.6), 0.45)


@pytest.mark.parametrize("sequence", SEQUENCES, ids=lambda f: f.__name__)
def test_adversarial_sequence_never_stalls_with_protections(sequence):
    stalled = run(sequence, protections=True).readout().stalled
    assert not stalled.any(), [sc.name for sc, s in zip(SCENARIOS, stalled, strict=True) if s]


def test_the_sequences_do_stall_without_protections():
    stalled = {seq.__name__: bool(run(seq, protections=False).readout().stalled.any()) for seq in SEQUENCES}
    assert stalled["lockup_at_standstill"] and stalled["top_gear_lockup_from_rest"], stalled
    assert sum(stalled.values()) >= 3, stalled


def test_overrides_and_refusals_are_counted():
    sim = run(top_gear_lockup_from_rest, protections=True)
    r = sim.readout()
    at_rest = np.array([sc.start_speed_kmh == 0 for sc in SCENARIOS])
    assert (r.overridden[at_rest] > 0).all()  # the lock-up was withheld at rest
    assert (r.rejected > 0).all()  # 6th gear from rest would put the input far below the minimum speed
    off = run(top_gear_lockup_from_rest, protections=False).readout()
    assert (off.overridden == 0).all()


def test_upshift_refused_exactly_below_the_minimum_speed():
    sim = Simulator("paper-14t", n=2, protections=True)
    w_min = sim.P[L.P_W_MIN]
    ratios = sim.driveline.gearbox.ratios * sim.driveline.gearbox.final_drive
    r = sim.driveline.body.wheel_radius
    # rolling in 2nd: 3rd gear's input would turn just above / just below the minimum speed
    speeds = [w_min * 1.02 / ratios[2] * r, w_min * 0.98 / ratios[2] * r]
    sim.reset([Scenario(start_speed_kmh=v * 3.6, start_gear=2, target_speed_kmh=80.0) for v in speeds])
    sim.advance(np.array([[3, 0, 0.3], [3, 0, 0.3]]), 0.1)
    out = sim.readout()
    assert out.rejected.tolist() == [0, 1]
    assert out.target_gear.tolist() == [3, 2]


def test_protections_off_changes_nothing():
    a, b = run(lockup_during_every_shift, False), Simulator("paper-14t", n=len(SCENARIOS))
    b.reset(SCENARIOS)
    for k in range(STEPS):
        b.advance(np.array([lockup_during_every_shift(k, b)] * len(SCENARIOS), dtype=float), 0.1)
    np.testing.assert_array_equal(a.S, b.S)
    np.testing.assert_array_equal(a.I, b.I)


@pytest.mark.parametrize("gear_action", ["absolute", "relative"])
def test_random_steps_never_stall(gear_action):
    """10^5 random env steps (uniform random actions) over grades 0..40 %, both soils, payloads to 8 t."""
    n, steps = 100, 500
    cfg = {"randomize": True, "random_grade_pct": [0.0, 40.0], "random_soils": ["road", "soft"],
           "random_payload_kg": [0.0, 8000.0], "random_start_speed_kmh": [0.0, 30.0],
           "random_target_speed_kmh": [12.0, 80.0], "gear_action": gear_action, "time_budget_s": 20.0}
    env = AccelerationVectorEnv(num_envs=n, config=cfg, version=1)
    env.action_space.seed(0)
    env.reset(seed=0)
    d = env.core.sim.driveline
    stall_force = float(converter_curve(d, 1).force[0])  # what holds_on_grade compares, computed once here
    stalls = overridden = rejected = episodes = 0
    for _ in range(steps):
        for sc in env.scenarios:
            mass, alpha = d.body.mass + sc.payload_kg, math.atan(sc.grade_pct / 100)
            cap = d.soil(sc.soil).adhesion * mass * d.body.gravity * math.cos(alpha)
            assert min(stall_force, cap) >= mass * d.body.gravity * math.sin(alpha), sc  # holdable
        _, _, term, trunc, info = env.step(env.action_space.sample())
        done = term | trunc
        episodes += int(np.sum(done))
        stalls += int(np.sum(info["stalled"] & done))
        overridden += int(np.sum(info["overridden_lockup"][done]))
        rejected += int(np.sum(info["rejected_shifts"][done]))
    assert stalls == 0
    assert episodes > n and overridden > 0 and rejected > 0  # whole episodes ran, and the protections acted
