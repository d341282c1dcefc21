"""tcenv/Acceleration-v4: many vehicles, the vehicle context, and v3 where both are off."""

import gymnasium as gym
import numpy as np
import pytest

import tcenv  # noqa: F401  (registers the ids)
from tcenv import units
from tcenv.analysis.matching import stall_speed
from tcenv.analysis.vehicle_draw import vehicle_set_members
from tcenv.config.fields import ConfigError
from tcenv.config.presets import load_preset
from tcenv.config.vehicle_sets import load_vehicle_set
from tcenv.envs.observation import CONTEXT_OBSERVATION, OBSERVATIONS
from tcenv.envs.vector import AccelerationVectorEnv
from tcenv.sim import layout as L

V4 = "tcenv/Acceleration-v4"
N_CONTEXT = len(CONTEXT_OBSERVATION)


def _episodes(env, seed, n, actions):
    out = []
    obs, _ = env.reset(seed=seed)
    for _ in range(n):
        names = [env.unwrapped.vehicle.name]
        rows = [obs]
        for a in actions:
            obs, _, term, trunc, _ = env.step(a)
            rows.append(obs)
            if term or trunc:
                break
        out.append((names, np.array(rows)))
        obs, _ = env.reset()
    return out


def test_each_episode_drives_a_vehicle_of_the_set_drawn_from_the_seed():
    space = gym.make(V4).action_space
    space.seed(0)
    actions = [space.sample() for _ in range(30)]
    a = _episodes(gym.make(V4), 3, 6, actions)
    b = _episodes(gym.make(V4), 3, 6, actions)
    for (na, oa), (nb, ob) in zip(a, b, strict=True):
        assert na == nb
        np.testing.assert_array_equal(oa, ob)
    names = [n[0] for n, _ in a]
    members = {m.config.name for m in vehicle_set_members(load_vehicle_set("train"), load_preset("paper-14t"))}
    assert set(names) <= members and len(set(names)) > 1


def test_a_reset_option_picks_the_vehicle():
    env = gym.make(V4).unwrapped
    env.reset(seed=0, options={"vehicle": 17})
    assert env.vehicle.name == "train-017" and env.vehicle_index == 17
    assert env.core.sim.config.vehicle.mass_kg == env.fleet.members[17].config.vehicle.mass_kg
    with pytest.raises(ConfigError, match=r"vehicle 256 is out of range: allowed 0 <= vehicle < 256"):
        env.reset(options={"vehicle": 256})
    with pytest.raises(ConfigError, match="needs a vehicle set"):
        gym.make("tcenv/Acceleration-v3").reset(options={"vehicle": 1})


def test_the_context_entries_are_the_vehicles_descriptors():
    env = gym.make(V4).unwrapped
    obs, _ = env.reset(seed=1, options={"vehicle": 5, "scenario": {"payload_kg": 2000.0, "target_speed_kmh": 40.0}})
    cfg = env.vehicle
    d = cfg.build()
    ctx = obs[-N_CONTEXT:]
    # from the configuration's own values (kW, kg, ratios, rpm), not the env's tables
    power_w, mass = cfg.engine.max_power_kw * 1e3, cfg.vehicle.mass_kg + 2000.0
    w_rated = units.rpm_to_rad_s(cfg.engine.rated_speed_rpm)
    overall = np.array(cfg.gearbox.ratios) * cfg.gearbox.final_drive
    expected = [power_w / mass / 20.0,
                stall_speed(d.engine, d.converter) / w_rated,
                cfg.converter.kh0 / 3.0,  # the cubic converter honours the catalogue stall torque ratio
                cfg.gearbox.ratios[0] / cfg.gearbox.ratios[-1] / 10.0,
                w_rated * cfg.vehicle.wheel_radius_m / overall[0] / 30.0,  # 1st gear, the start gear
                w_rated * cfg.vehicle.wheel_radius_m / overall[1] / 30.0]
    np.testing.assert_allclose(ctx, expected, rtol=1e-5)
    # the gear speeds follow the target gear
    env.core.sim.I[0, L.I_PENDING] = 6
    ctx6 = env.core.observation_one()[-N_CONTEXT:]
    assert ctx6[4] == ctx6[5] == pytest.approx(w_rated * cfg.vehicle.wheel_radius_m / overall[5] / 30.0, rel=1e-5)


def test_hidden_context_is_the_visible_observation_without_it():
    space = gym.make(V4).action_space
    space.seed(2)
    actions = [space.sample() for _ in range(40)]
    visible = _episodes(gym.make(V4), 9, 3, actions)
    hidden = _episodes(gym.make(V4, config={"observation_context": False}), 9, 3, actions)
    assert gym.make(V4, config={"observation_context": False}).observation_space.shape == (26,)
    for (nv, ov), (nh, oh) in zip(visible, hidden, strict=True):
        assert nv == nh
        np.testing.assert_array_equal(ov[:, :-N_CONTEXT], oh)


def test_v4_without_its_vehicles_and_context_is_v3():
    cfg = {"vehicles": None, "observation_context": False}
    space = gym.make(V4).action_space
    space.seed(4)
    actions = [space.sample() for _ in range(60)]
    a = gym.make(V4, config=cfg)
    b = gym.make("tcenv/Acceleration-v3")
    assert a.unwrapped.config.replace(vehicles=None) == b.unwrapped.config
    for ep_a, ep_b in zip(_episodes(a, 7, 3, actions), _episodes(b, 7, 3, actions), strict=True):
        np.testing.assert_array_equal(ep_a[1], ep_b[1])
    assert a.observation_space.shape == (len(OBSERVATIONS["tractive"]),)


def test_the_native_vector_env_refuses_many_vehicles_and_names_the_way():
    with pytest.raises(ConfigError, match="vectorization_mode='sync'"):
        AccelerationVectorEnv(num_envs=2, version=4)
    venv = AccelerationVectorEnv(num_envs=2, version=4, config={"vehicles": None})  # one vehicle: batched
    assert venv.reset(seed=0)[0].shape == (2, 32)


def test_a_bad_vehicle_set_file_names_the_key(tmp_path):
    p = tmp_path / "fleet.toml"
    p.write_text('name = "f"\nversion = "1"\ncount = 2\nseed = 0\n[ranges]\npower_scale = [0.9, 9.0]\n')
    with pytest.raises(ConfigError, match=r"fleet.toml: ranges.power_scale\[1\] = 9.0 is out of range: allowed"):
        gym.make(V4, config={"vehicles": str(p)})
    p.write_text('name = "f"\nversion = "1"\ncount = 2\nseed = 0\n[ranges]\nmass_scale = [0.9, 1.0]\n')
    env = gym.make(V4, config={"vehicles": str(p)}).unwrapped
    env.reset(seed=0)
    assert env.vehicle.name in ("f-000", "f-001") and len(env.fleet) == 2


def test_every_training_vehicle_starts_every_kind_of_drawn_episode():
    # rolling starts pick a start gear per vehicle; a wide 1st-2nd step leaves no gear in the band
    # [ROLLING_START_MIN_RPM, 95 % of the over-speed limit] at some speeds: the lowest gear below the limit
    env = gym.make(V4).unwrapped
    for k in range(len(env.fleet)):
        rng = np.random.default_rng(k)
        core = env.fleet.core(k)
        for _ in range(12):
            core.reset_rows([0], [core.pick_scenario(rng, None)])
            w_e = core.sim.S[0, L.S_WE]
            assert core.sim.driveline.engine.omega_stall < w_e <= core.sim.P[L.P_W_MAX], k


def test_two_sets_of_one_name_draw_their_own_vehicles(tmp_path):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text('name = "f"\nversion = "1"\ncount = 2\nseed = 0\n[ranges]\nmass_scale = [0.7, 0.8]\n')
    b.write_text('name = "f"\nversion = "1"\ncount = 5\nseed = 0\n[ranges]\nmass_scale = [1.3, 1.4]\n')
    fa = gym.make(V4, config={"vehicles": str(a)}).unwrapped.fleet
    fb = gym.make(V4, config={"vehicles": str(b)}).unwrapped.fleet
    assert (len(fa), len(fb)) == (2, 5)
    assert all(m.config.vehicle.mass_kg < 0.8 * 14000.0 + 1e-6 for m in fa.members)
    assert all(m.config.vehicle.mass_kg >= 1.3 * 14000.0 for m in fb.members)
    assert fb.core(1).sim.config.vehicle.mass_kg == fb.members[1].config.vehicle.mass_kg
