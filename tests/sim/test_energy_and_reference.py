"""The simulator against independent references: energy conservation, scipy's solve_ivp, steady state."""

import numpy as np
import pytest

from agents.baselines.paper import PaperPolicy
from tcenv.analysis.tractive import converter_curve, locked_curve, slope_speed
from tcenv.config import load_preset
from tcenv.config.scenario import Scenario
from tcenv.sim.reference import reference_run
from tcenv.sim.run import accelerate
from tcenv.sim.simulator import Simulator
from tcenv.units import M_S_TO_KMH, grade_percent_to_angle


def replay(commands):
    def policy(ro):
        k = min(round(ro.time[0] / 0.1), commands.shape[0] - 1)
        return commands[k]
    return policy


# every dissipation the audit books (docs/design.md section 3: converter, clutch, mesh, tyre, rolling, aero)
LOSS_TERMS = {"converter_loss", "lockup_loss", "shift_clutch_loss", "gear_loss", "tyre_slip_loss", "rolling_loss",
              "aero_loss"}


def _assert_losses_dissipate(e):
    """Each loss term is >= 0 (to rounding, 1e-6 of the engine work): a loss never creates energy."""
    assert {k for k in e if k.endswith("_loss")} == LOSS_TERMS  # no loss term left out of the check
    tiny = 1e-6 * np.maximum(np.abs(e["engine_work"]), 1.0)
    for term in sorted(LOSS_TERMS):
        assert np.all(e[term] >= -tiny), (term, e[term])


@pytest.mark.parametrize("scenario", [
    Scenario(target_speed_kmh=60.0),
    Scenario(grade_pct=15.0, target_speed_kmh=15.0),
    Scenario(soil="soft", grade_pct=5.0, target_speed_kmh=18.0),
    Scenario(start_speed_kmh=30.0, start_gear=3, target_speed_kmh=70.0),
    Scenario(payload_kg=6000.0, target_speed_kmh=45.0),
    Scenario(grade_pct=5.0, adhesion_scale=0.1, target_speed_kmh=8.0),  # on ice: the wheels spin
])
def test_energy_audit_closes(scenario):
    res = accelerate(PaperPolicy(), scenario)
    e = res.energy
    assert res.end_reason == ["target"]
    assert abs(e["residual_relative"][0]) < 5e-3  # the bar: 0.5 %
    assert abs(e["residual_relative"][0]) < 1e-4  # what the kernel actually achieves
    _assert_losses_dissipate(e)


def test_tyre_slip_loss_is_booked_when_the_wheels_spin():
    """Pulling away up 5 % on ice (adhesion 0.08) the 1st-gear converter out-pulls the tyres (cap 11 kN): they
    spin and most of the engine work goes into the slip, a positive loss, not just a non-negative one."""
    res = accelerate(PaperPolicy(), Scenario(grade_pct=5.0, adhesion_scale=0.1, target_speed_kmh=8.0))
    e = res.energy
    assert res.end_reason == ["target"]
    _assert_losses_dissipate(e)
    assert e["tyre_slip_loss"][0] > 0.1 * e["engine_work"][0]


def test_energy_audit_with_engine_braking_and_hill_hold():
    sim = Simulator("paper-14t", n=2)
    sim.reset([Scenario(start_speed_kmh=40.0, start_gear=3, target_speed_kmh=90.0), Scenario(grade_pct=30.0)])
    for k in range(100):
        lock = 1.0 if k > 5 else 0.0
        sim.advance(np.array([[3, lock, 0.0], [1, 0, 0.0]]), 0.1)
    e = sim.energy_audit()
    assert np.all(np.abs(e["residual_relative"]) < 1e-4)
    _assert_losses_dissipate(e)  # also with power flowing back through the gears (mesh loss with 1/eta)
    assert e["engine_work"][0] < 0  # the vehicle drives the closed-throttle engine (engine braking)
    ro = sim.readout()
    assert ro.speed[1] == 0.0  # held on a 30 % grade at idle: no roll-back


def test_fixed_step_matches_reference_integrator(flat60):
    res = accelerate(PaperPolicy(), flat60)
    ref = reference_run("paper-14t", flat60, res.commands[:, 0, :])
    assert not ref.stalled and np.isfinite(ref.target_time)
    errors = {}
    for h in (0.01, 0.005, 0.0025):
        r = accelerate(replay(res.commands[:, 0, :]), flat60, substep_s=h)
        errors[h] = abs(r.target_time[0] / ref.target_time - 1.0)
    assert errors[0.005] < 5e-3  # within 0.5 % at the default sub-step
    assert errors[0.0025] < errors[0.005] < errors[0.01]  # and it converges as h shrinks
    # the events of a shift: lock-up sticks, gear clutch hands over, the oncoming clutch locks
    kinds = {k for _, k, _ in ref.events}
    assert {"stick", "release", "shift_done", "ramp_end"} <= kinds


def test_reference_agrees_on_a_hill_start():
    sc = Scenario(grade_pct=20.0, target_speed_kmh=12.0)
    res = accelerate(PaperPolicy(), sc)
    ref = reference_run("paper-14t", sc, res.commands[:, 0, :])
    assert res.target_time[0] == pytest.approx(ref.target_time, rel=5e-3)


@pytest.mark.parametrize("grade,gear,locked", [(10.0, 2, True), (0.0, 6, True), (35.0, 1, False)])
def test_steady_state_speed_matches_analysis(grade, gear, locked):
    preset = load_preset("paper-14t")
    d = preset.build()
    alpha = float(grade_percent_to_angle(grade))
    f = d.soil("road").rolling_coefficient
    curve = (locked_curve if locked else converter_curve)(d, gear, alpha, f, n=800)
    v_ss = slope_speed(d, alpha, f, curves=[curve]).v
    sim = Simulator(preset, n=1)
    v0 = 0.9 * v_ss * M_S_TO_KMH
    sim.reset(Scenario(grade_pct=grade, start_speed_kmh=v0, start_gear=gear, target_speed_kmh=150.0), lockup=locked)
    u = np.array([gear, 1.0 if locked else 0.0, 1.0])
    for _ in range(900):
        sim.advance(u, 0.1)
    ro = sim.readout()
    assert abs(ro.acceleration[0]) < 1e-3  # settled
    assert ro.speed[0] == pytest.approx(v_ss, rel=0.01)
