"""v3's tractive features against the tractive curves of tcenv.analysis, computed per vehicle mass."""

import gymnasium as gym
import numpy as np
import pytest

from tcenv.analysis.tractive import tractive_curves
from tcenv.envs.observation import N_OBS, OBSERVATIONS, TRACTIVE_OBSERVATION
from tcenv.physics import vehicle as veh
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim import layout as L


def _expected(env, v):
    """The 8 tractive quantities (m/s^2, s) of vehicle 0 at speed ``v`` (m/s) from the analysis' curves.

    The curves of ``tractive_curves`` for the vehicle's mass, grade, soil and adhesion give each gear and
    mode's steady acceleration where they exist; outside, the wheel force is zero: ``-R(v) / m_eq``, with
    ``m_eq`` read back from the curve's own first point.
    """
    sim = env.unwrapped.core.sim
    d, b = sim.driveline, sim.driveline.body
    mass, alpha, f_roll, phi = (float(sim.X[0, k]) for k in (L.X_MASS, L.X_ALPHA, L.X_FROLL, L.X_PHI))
    curves = tractive_curves(d.with_mass(mass), alpha, f_roll, n=400, adhesion=phi)
    cap = float(veh.adhesion_limit(phi, mass, b.gravity, alpha))

    def load(x):
        return float(veh.road_load(x, f_roll, mass, b.gravity, alpha, b.air_density, b.drag_area))

    def acc(gear, locked, x, outside=True):
        c = curves[(N_GEARS if locked else 0) + gear - 1]
        if c.v[0] <= x <= c.v[-1]:
            return float(np.interp(x, c.v, c.acceleration))
        if not outside:
            return -np.inf
        m_eq = (min(float(c.force[0]), cap) - load(float(c.v[0]))) / float(c.acceleration[0])
        return -load(x) / m_eq

    g = int(sim.I[0, L.I_PENDING])
    out = [acc(min(max(g + offset, 1), N_GEARS), locked, v)
           for offset, locked in ((0, False), (0, True), (1, False), (1, True), (-1, False), (-1, True))]
    out.append(max(acc(gg, lk, v) for gg in range(1, N_GEARS + 1) for lk in (False, True)))
    # the envelope's time to go: the integral of dv / a_env from v to the target, a_env at least 0.05 m/s^2
    vs = np.linspace(v, float(sim.X[0, L.X_VTARGET]), 2001)
    a_env = [max(acc(gg, lk, x, outside=False) for gg in range(1, N_GEARS + 1) for lk in (False, True)) for x in vs]
    inv = 1.0 / np.maximum(a_env, 0.05)
    out.append(float(np.sum(0.5 * (inv[1:] + inv[:-1]) * np.diff(vs))))
    return np.array(out)


@pytest.mark.parametrize("scenario", [
    {"grade_pct": 10.0, "target_speed_kmh": 40.0},
    {"grade_pct": 3.0, "soil": "soft", "payload_kg": 4000.0, "target_speed_kmh": 35.0},
    {"grade_pct": 0.0, "target_speed_kmh": 70.0, "start_speed_kmh": 30.0, "start_gear": 3},
])
def test_features_are_the_steady_accelerations_of_the_analysis(scenario):
    env = gym.make("tcenv/Acceleration-v3")
    obs, _ = env.reset(seed=0, options={"scenario": scenario})
    assert obs.shape == (len(OBSERVATIONS["tractive"]),) == (N_OBS + len(TRACTIVE_OBSERVATION),)
    scales = np.array([e.scale for e in TRACTIVE_OBSERVATION])
    sim = env.unwrapped.core.sim
    seen = 0
    for step in range(80):
        # up every 2 s, the lock-up closed after 3 s, full throttle
        obs, _, term, trunc, _ = env.step(np.array([2 if step % 20 == 19 else 1, int(step >= 30), 1]))
        if term or trunc:
            break
        if step % 10 == 9 and not sim.I[0, L.I_GB] > 0:  # not during a shift
            v = float(sim.S[0, L.S_WV] * sim.P[L.P_R])
            want = np.clip(_expected(env, v) / scales, [e.low for e in TRACTIVE_OBSERVATION],
                           [e.high for e in TRACTIVE_OBSERVATION])
            np.testing.assert_allclose(obs[N_OBS:N_OBS + 7], want[:7], atol=2e-3, err_msg=f"step {step}")
            # the time to go: the env's 64-point table against a fine integral
            np.testing.assert_allclose(obs[-1], want[-1], rtol=0.02, atol=2e-3, err_msg=f"step {step}")
            seen += 1
    assert seen >= 3
    env.close()


def test_an_upshift_pays_where_the_next_gears_acceleration_is_higher():
    # on the flat from rest, 1st gear on the converter: at a low speed 1st is better, near 1st's top 2nd is
    env = gym.make("tcenv/Acceleration-v3")
    env.reset(seed=0, options={"scenario": {"target_speed_kmh": 60.0}})
    i_cur, i_up = N_OBS + 0, N_OBS + 2
    obs, *_ = env.step(np.array([1, 0, 1]))
    assert obs[i_cur] > obs[i_up]
    for _ in range(200):
        obs, _, term, *_ = env.step(np.array([1, 0, 1]))
        if obs[i_up] > obs[i_cur] or term:
            break
    assert obs[i_up] > obs[i_cur], "2nd gear never became better than 1st"
    env.close()


def test_the_envelope_potential_of_v3_is_minus_the_observed_time_to_go():
    # the potential reads the features' own time-to-go tables: Phi = -T(v), T the observed entry times 10 s
    env = gym.make("tcenv/Acceleration-v3", config={"shaping_potential": "envelope"})
    obs, _ = env.reset(seed=0, options={"scenario": {"grade_pct": 6.0, "target_speed_kmh": 30.0}})
    core = env.unwrapped.core
    assert core.time_to_go is core.observer.tractive.time_to_go
    for _ in range(6):
        assert core.potential()[0] == pytest.approx(-obs[-1] * 10.0, rel=1e-6)
        assert 0.0 < obs[-1] < 6.0
        obs, *_ = env.step(np.array([1, 0, 1]))
    env.close()
