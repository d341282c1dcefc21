"""The "governor" rules: the TCU's upshift refusal lifted while the lock-up is open and the gear is at its top.

Each rule is checked on states built for it (the gearbox input just above and below the engine's rated
speed, the lock-up open and slipping), against the action masks that must agree with the simulator, and on
the case it was made for: a hauler whose 1st gear reaches the governor below the speed at which 2nd gear's
input turns at the minimum speed (haulers-006 on grade2-0-8, docs/results.md), reached only when the
upshift goes through.
"""

import numpy as np
import pytest

from tcenv.analysis.vehicle_draw import vehicle_set_members
from tcenv.config.presets import load_preset
from tcenv.config.scenario import Scenario
from tcenv.config.suites import load_suite
from tcenv.config.vehicle_sets import load_vehicle_set
from tcenv.envs.masks import action_masks
from tcenv.sim import layout as L
from tcenv.sim.reference import reference_run
from tcenv.sim.run import accelerate
from tcenv.sim.simulator import Simulator
from tcenv.units import M_S_TO_KMH


def _rolling_in_first(protections):
    """Three haulers-006 rolling in 1st, its turbine at 105 %, 95 % and 105 % of the engine's rated speed.

    Its 1st-to-2nd step exceeds rated over minimum speed, so 2nd gear's input would turn below the minimum
    speed in all three (checked). The converter is open, the engine 2 % faster than the turbine; the third's
    lock-up is half engaged (releasing, slipping).
    """
    vehicle, _ = _hauler_trap()
    sim = Simulator(vehicle, n=3, protections=protections)
    ratios = sim.driveline.gearbox.ratios * sim.driveline.gearbox.final_drive
    r, w_rated = sim.driveline.body.wheel_radius, sim.P[L.P_E_WR]
    turbine = np.array([1.05, 0.95, 1.05]) * w_rated
    sim.reset([Scenario(start_speed_kmh=float(w / ratios[0] * r * M_S_TO_KMH), start_gear=1, target_speed_kmh=20.0)
               for w in turbine])
    np.testing.assert_allclose(sim.S[:, L.S_WT], turbine, rtol=1e-9)
    assert (turbine * ratios[1] / ratios[0] < sim.P[L.P_W_MIN]).all()
    sim.S[:, L.S_WE] = 1.02 * turbine
    sim.S[2, L.S_LUF] = 0.5
    return sim


@pytest.mark.parametrize(("protections", "started"), [
    (False, [True, True, True]),  # no protections: nothing is refused
    (True, [False, False, False]),  # v1's: 2nd's input below the minimum speed is refused
    ("governor", [True, False, False]),  # only with 1st at its top and the lock-up fully open
])
def test_the_refusal_is_lifted_only_on_the_governor_with_the_lock_up_open(protections, started):
    sim = _rolling_in_first(protections)
    # the masks are read before the command: a masked policy must see what the simulator will do
    masks = action_masks(sim, throttle_levels=2, gear_action="absolute")
    sim.advance(np.array([[2, 0, 1.0]] * 3), 0.01)
    out = sim.readout()
    assert (out.target_gear == 2).tolist() == started
    assert (out.rejected == 0).tolist() == started
    assert masks[:, 1].tolist() == started  # the 2nd-gear column


def test_an_unknown_rule_is_refused_by_name():
    with pytest.raises(ValueError, match="governor"):
        Simulator("paper-14t", protections="yes")  # type: ignore[arg-type]
    assert Simulator("paper-14t", protections=np.bool_(True)).protections is True


def _hauler_trap():
    vehicle = next(d.config for d in vehicle_set_members(load_vehicle_set("haulers"), load_preset("paper-14t"))
                   if d.config.name == "haulers-006")
    scenario = next(s for s in load_suite("hauler").scenarios if s.name == "grade2-0-8")
    return vehicle, scenario


def _upshifts_to_third(readout):
    """The next gear up to 3rd at full throttle, the lock-up open (2nd on the converter tops out below 8 km/h)."""
    return np.column_stack([np.minimum(readout.target_gear + 1, 3), np.zeros(1), np.ones(1)])


def test_the_hauler_whose_first_gear_tops_out_early_reaches_its_target_only_through_the_upshift():
    vehicle, scenario = _hauler_trap()
    sim = Simulator(vehicle, n=1)
    ratios = sim.driveline.gearbox.ratios * sim.driveline.gearbox.final_drive
    r, w_min, w_rated = sim.driveline.body.wheel_radius, sim.P[L.P_W_MIN], sim.P[L.P_E_WR]
    # the trap as numbers: 2nd gear's input reaches the minimum speed only above the speed at which 1st
    # gear's input is at the rated speed, so 1st is at its top on the governor before 2nd is allowed
    v_second_allowed = w_min / ratios[1] * r
    assert w_rated / ratios[0] * r < v_second_allowed < scenario.target_speed_kmh / M_S_TO_KMH

    refused = accelerate(_upshifts_to_third, scenario, preset=vehicle, protections=True, integrator="adaptive")
    # every period's 2nd-gear command refused: 1st gear on the converter sits at the governor below the target
    assert np.isnan(refused.target_time[0]) and refused.rejected[0] == refused.commands.shape[0]
    through = accelerate(_upshifts_to_third, scenario, preset=vehicle, protections="governor",
                         integrator="adaptive")
    assert np.isfinite(through.target_time[0]) and through.trace["gear"][-1, 0] == 3
    # the shift went through with 1st at its top (its input at the rated speed), below the speed v1's rules ask for
    first_in_second = int(np.argmax(through.trace["target_gear"][:, 0] == 2))
    assert through.trace["speed"][first_in_second, 0] < v_second_allowed
    assert through.trace["turbine_speed"][first_in_second - 1, 0] >= w_rated


def test_the_reference_integrator_follows_the_governor_rules():
    vehicle, scenario = _hauler_trap()
    run = accelerate(_upshifts_to_third, scenario, preset=vehicle, protections="governor")
    commands = np.vstack([run.commands[:, 0, :], np.repeat(run.commands[-1:, 0, :], 20, axis=0)])
    ref = reference_run(vehicle, scenario, commands, protections="governor")
    assert np.isfinite(ref.target_time) and abs(run.target_time[0] / ref.target_time - 1.0) < 2.5e-3


def test_a_vehicle_whose_steps_stay_below_rated_over_minimum_speed_never_meets_the_rule():
    """paper-14t's largest step (1.88) is below rated over minimum speed (2.3): the rules give the same runs.

    Where the gearbox input is at the rated speed the next gear's is above the minimum, so nothing is lifted:
    random commands, absolute gears (skips included), both soils and steep grades, bit for bit.
    """
    sim = Simulator("paper-14t")
    ratios = sim.driveline.gearbox.ratios
    assert (ratios[:-1] / ratios[1:]).max() < sim.P[L.P_E_WR] / sim.P[L.P_W_MIN]
    rng = np.random.default_rng(3)
    scenarios = [Scenario(name=f"s{i}", grade_pct=g, soil=soil, target_speed_kmh=90.0)
                 for i, (g, soil) in enumerate([(0.0, "road"), (12.0, "road"), (25.0, "soft"), (4.0, "soft")])]
    commands = np.column_stack([rng.integers(1, 7, 300), rng.integers(0, 2, 300), rng.uniform(0, 1, 300)])
    runs = []
    for rules in (True, "governor"):
        s = Simulator("paper-14t", n=len(scenarios), protections=rules)
        s.reset(scenarios)
        for u in commands:
            s.advance(np.repeat(u[None, :], len(scenarios), axis=0), 0.1)
        runs.append((s.S.copy(), s.I.copy()))
    assert runs[0][1][:, L.I_REJECTED].sum() > 0  # v1's refusals were met
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
