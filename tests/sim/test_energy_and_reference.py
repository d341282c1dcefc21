"""The simulator against independent references: energy conservation, scipy's solve_ivp, steady state."""

import numpy as np
import pytest

from agents.baselines.paper import PaperPolicy
from agents.baselines.tractive_envelope import TractiveEnvelopePolicy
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
@pytest.mark.parametrize("integrator", ["fixed", "adaptive"])
def test_energy_audit_closes(scenario, integrator):
    res = accelerate(PaperPolicy(), scenario, integrator=integrator)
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


@pytest.mark.parametrize("integrator", ["fixed", "adaptive"])
def test_energy_audit_with_engine_braking_and_hill_hold(integrator):
    sim = Simulator("paper-14t", n=2, integrator=integrator)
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


# the reference replays the commands of a run held 2 s longer, so that it does not run out of them first
PAD = 20


def _padded(commands):
    return np.vstack([commands, np.repeat(commands[-1:], PAD, axis=0)])


@pytest.mark.parametrize(("suite", "name", "protections"), [
    ("default", "flat-0-60", False), ("default", "grade10-0-30", False), ("hills", "grade15-0-20", True),
    ("soft-soil", "soft-laden-0-20", False), ("heldout", "soft-grade3-0-22", True)])
def test_adaptive_integrator_matches_the_reference(suite, name, protections):
    """Shifts, lock-up engagements and releases, a near-asymptotic finish: both integrators within 0.25 %."""
    from tcenv.config.suites import load_suite

    sc = next(s for s in load_suite(suite).scenarios if s.name == name)
    res = accelerate(TractiveEnvelopePolicy() if protections else PaperPolicy(), sc, protections=protections)
    commands = _padded(res.commands[:, 0, :])
    ref = reference_run("paper-14t", sc, commands, protections=protections)
    assert np.isfinite(ref.target_time) and not ref.stalled
    for integrator in ("fixed", "adaptive"):
        sim = Simulator("paper-14t", n=1, protections=protections, integrator=integrator)
        r = accelerate(replay(commands), sc, sim=sim)
        assert abs(r.target_time[0] / ref.target_time - 1.0) < 2.5e-3, integrator


def test_a_link_released_at_its_capacity_does_not_stick_again_in_the_reference():
    """The lock-up breaking away during a shift on a 15 % grade: the fine fixed step and the reference agree.

    The reference once stuck a link again at the instant it broke away (its slip is still zero there) and
    held it past its capacity until its ramp ended; the simulator at 0.2 ms was then 0.9 % off it.
    """
    from tcenv.config.suites import load_suite

    sc = next(s for s in load_suite("hills").scenarios if s.name == "grade15-0-20")
    res = accelerate(TractiveEnvelopePolicy(), sc, protections=True)
    commands = _padded(res.commands[:, 0, :])
    ref = reference_run("paper-14t", sc, commands, protections=True)
    assert ("release" in {k for _, k, _ in ref.events}) and ref.target_time > 0
    fine = accelerate(replay(commands), sc, sim=Simulator("paper-14t", n=1, protections=True, substep_s=2e-4))
    assert abs(fine.target_time[0] / ref.target_time - 1.0) < 1e-4
