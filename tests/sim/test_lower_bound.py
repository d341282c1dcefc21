"""The certified lower bound (tcenv.sim.lower_bound): hand-worked cases, the relaxation's premises, and
that it stays below every run."""

import math

import numpy as np
import pytest

from agents.baselines.paper import PaperPolicy
from agents.baselines.tractive_envelope import TractiveEnvelopePolicy
from agents.search.envelope_search import EnvelopeSearchPolicy
from tcenv.config.presets import load_preset
from tcenv.config.scenario import Scenario
from tcenv.config.suites import load_suite
from tcenv.physics.gearbox import gear_output_torque
from tcenv.sim.lower_bound import Relaxation, bound_of_relaxation, lower_bound_s, max_full_load_power, relaxation
from tcenv.sim.run import accelerate

KMH = 1 / 3.6


def _bare(**kw) -> Relaxation:
    """A relaxed vehicle with no road load, no reservoir and an adhesion cap too high to matter."""
    base = dict(mass_kg=10000.0, p_max_w=100e3, eta_max=0.9, f_cap_n=1e9, f_rg_n=0.0, rho_cda=0.0,
                reservoir0_j=0.0, v_start_m_s=0.0, v_target_m_s=20.0)
    base.update(kw)
    return Relaxation(**base)


def test_pure_power_limit_is_kinetic_energy_over_power():
    # nothing but eta*P: T = m v^2 / (2 eta P), whatever the grid
    rx = _bare()
    hand = 0.5 * 10000.0 * 20.0**2 / (0.9 * 100e3)
    lb = bound_of_relaxation(rx, intervals=50)
    assert lb <= hand
    assert lb == pytest.approx(hand, rel=1e-4)


def test_the_reservoir_is_spent_on_the_way():
    # a reservoir of R joules shortens the power-limited run by R / (eta P)
    hand = (0.5 * 10000.0 * 20.0**2 - 50e3) / (0.9 * 100e3)
    assert bound_of_relaxation(_bare(reservoir0_j=50e3)) == pytest.approx(hand, rel=1e-4)


def test_constant_force_phase_is_momentum_over_net_force():
    # an adhesion cap low enough that the power never binds: T = m dv / (F_cap - F_rg), a constant force
    rx = _bare(f_cap_n=3000.0, f_rg_n=1000.0, v_target_m_s=5.0)
    hand = 10000.0 * 5.0 / (3000.0 - 1000.0)
    lb = bound_of_relaxation(rx)
    assert lb <= hand
    assert lb == pytest.approx(hand, rel=1e-4)


def test_unreachable_when_adhesion_cannot_beat_the_road_load():
    assert math.isinf(bound_of_relaxation(_bare(f_cap_n=900.0, f_rg_n=1000.0)))


def test_tight_where_the_tyre_slips_at_its_adhesion_limit_all_the_way():
    # on ice (adhesion 0.04) the tyre slips from the start: the vehicle runs at the adhesion force, and the
    # simulator's time is the constant-force time plus the converter's build-up from idle
    cfg = load_preset("paper-14t")
    sc = Scenario(name="ice", target_speed_kmh=5.0, adhesion_scale=0.05, time_limit_s=30.0)
    rx = relaxation(cfg, sc)
    hand = rx.mass_kg * 5.0 * KMH / (rx.f_cap_n - rx.f_rg_n)
    lb = lower_bound_s(cfg, sc)
    assert lb == pytest.approx(hand, rel=2e-3)  # the aero drag at walking pace is all that differs
    run = accelerate(PaperPolicy(), [sc], preset=cfg)
    assert run.reached[0]
    assert lb <= run.target_time[0] <= 1.1 * lb


def test_relaxed_vehicle_reads_the_preset_and_the_start_state():
    cfg = load_preset("paper-14t")
    rx = relaxation(cfg, Scenario(name="s", grade_pct=10.0))
    alpha = math.atan(0.10)
    assert rx.mass_kg == 14000.0
    assert rx.f_cap_n == pytest.approx(0.8 * 14000.0 * 9.81 * math.cos(alpha))
    assert rx.f_rg_n == pytest.approx(14000.0 * 9.81 * (0.015 * math.cos(alpha) + math.sin(alpha)))
    assert rx.eta_max == pytest.approx(0.98 * 0.95)  # the direct 4th gear and the final drive
    # at a standing start only the engine turns, at idle (700 rpm), weighted by eta_max
    j_e = 2.0 + 0.6
    assert rx.reservoir0_j == pytest.approx(0.9310 * 0.5 * j_e * (700 * math.pi / 30) ** 2, rel=1e-3)


@pytest.mark.parametrize("preset", ["paper-14t", "fmtv"])
def test_premises_of_the_relaxation_hold_in_the_physics(preset):
    cfg = load_preset(preset)
    d = cfg.build()
    # the engine: no throttle and no speed gives more than the bound on its full-load power
    p_max = max_full_load_power(cfg)
    w = np.linspace(0.0, 3.0 * d.engine.omega_rated, 3001)
    for thr in (0.0, 0.3, 1.0):
        assert np.all(d.engine.torque(w, thr) * w <= p_max)
    assert p_max >= float(np.max(d.engine.full_load_power(w)))
    # the converter dissipates: turbine power <= impeller power, driving, braking and backwards
    wp, wt = np.meshgrid(np.linspace(10.0, 300.0, 41), np.linspace(-50.0, 400.0, 61))
    m_p, m_t = d.converter.torques(wp.ravel(), wt.ravel())
    assert np.all(m_t * wt.ravel() <= m_p * wp.ravel() + 1e-9 * np.abs(m_p * wp.ravel()) + 1e-9)
    # a gear stage passes on at most eta of the power it takes, in both directions of power flow
    eta = max(d.gearbox.overall_efficiency(g) for g in range(1, d.gearbox.n_gears + 1))
    for g in range(1, d.gearbox.n_gears + 1):
        ratio, e = d.gearbox.overall_ratio(g), d.gearbox.overall_efficiency(g)
        for m_in, w_in in ((500.0, 100.0), (-500.0, 100.0), (500.0, -100.0)):
            p_out = gear_output_torque(m_in, w_in, ratio, e) * w_in / ratio
            assert p_out <= eta * m_in * w_in + 1e-9


def test_below_every_run_on_the_suites():
    cfg = load_preset("paper-14t")
    for name in ("default", "heldout"):
        scenarios = list(load_suite(name).scenarios)
        bounds = np.array([lower_bound_s(cfg, sc) for sc in scenarios])
        assert np.all(np.isfinite(bounds)) and np.all(bounds > 0)
        for policy in (PaperPolicy(), TractiveEnvelopePolicy(), EnvelopeSearchPolicy()):
            for protections in (False, True):
                run = accelerate(policy, scenarios, preset=cfg, protections=protections)
                t = np.where(run.reached, run.target_time, np.inf)
                assert np.all(bounds <= t), (name, policy.name, protections)


def test_rolling_start_counts_its_initial_speed():
    cfg = load_preset("paper-14t")
    standing = lower_bound_s(cfg, Scenario(name="a", target_speed_kmh=60.0))
    rolling = lower_bound_s(cfg, Scenario(name="b", start_speed_kmh=20.0, start_gear=2, target_speed_kmh=60.0))
    assert 0.0 < rolling < standing
