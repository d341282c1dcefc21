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
    p.write_text('name = "f"\nversion = "1"\ncount = 2\nseed = 0\n[ranges]\npower_scale = [0.9, 19.0]\n')
    with pytest.raises(ConfigError, match=r"fleet.toml: ranges.power_scale\[1\] = 19.0 is out of range: allowed"):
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


WIDE = {"vehicles": "train-wide", "random_follow_vehicle": True}


def _top_speed_kmh(config):
    from tcenv.analysis.tractive import slope_speed

    d = config.build()
    return slope_speed(d, 0.0, d.soil("road").rolling_coefficient).v * units.M_S_TO_KMH


def test_random_draws_follow_the_vehicle():
    env = gym.make("tcenv/Acceleration-v6", config=WIDE).unwrapped
    members = env.fleet.members
    k = int(np.argmax([m.config.vehicle.mass_kg for m in members]))  # the heaviest, about 120 t
    speed, payload = env.fleet.draw_scales(k)
    centre = load_preset("paper-14t")
    assert speed == pytest.approx(_top_speed_kmh(members[k].config) / _top_speed_kmh(centre), rel=1e-6)
    assert payload == pytest.approx(members[k].config.vehicle.mass_kg / centre.vehicle.mass_kg)
    assert speed < 0.5 and payload > 8.0
    c = env.config
    starts, targets, payloads = [], [], []
    for seed in range(60):
        env.reset(seed=seed, options={"vehicle": k})
        s = env.scenario
        starts.append(s.start_speed_kmh)
        targets.append(s.target_speed_kmh)
        payloads.append(s.payload_kg)
    starts, targets, payloads = np.array(starts), np.array(targets), np.array(payloads)
    assert np.all(targets >= c.random_target_speed_kmh[0] * speed - 1e-9)
    assert np.all(targets <= c.random_target_speed_kmh[1] * speed + 1e-9)
    assert np.all(targets - starts >= 10.0 * speed - 1e-9) and np.all(starts >= 0.0)
    assert np.all(payloads <= c.random_payload_kg[1] * payload) and payloads.max() > c.random_payload_kg[1]
    # every drawn target is one the vehicle reaches: below its top speed on the drawn conditions
    assert targets.max() < _top_speed_kmh(members[k].config)


def test_following_the_vehicle_needs_many():
    with pytest.raises(ConfigError, match=r"env.random_follow_vehicle = True needs env.vehicles"):
        gym.make("tcenv/Acceleration-v3", config={"random_follow_vehicle": True})


def test_without_the_option_every_vehicle_draws_from_the_ranges_as_given():
    off = gym.make("tcenv/Acceleration-v6", config={"vehicles": "train-wide"}).unwrapped
    k = int(np.argmax([m.config.vehicle.mass_kg for m in off.fleet.members]))
    off.reset(seed=0, options={"vehicle": k})
    assert (off.core.speed_scale, off.core.payload_scale) == (1.0, 1.0)
    targets = []
    for seed in range(30):
        off.reset(seed=seed, options={"vehicle": k})
        targets.append(off.scenario.target_speed_kmh)
    assert min(targets) >= off.config.random_target_speed_kmh[0]


def test_a_vehicle_equal_to_the_centre_draws_the_centres_scenarios(tmp_path):
    # every range at the centre's value: the member is paper-14t (K0 recomputed from its own stall speed)
    p = tmp_path / "centre.toml"
    p.write_text('name = "centre"\nversion = "1"\ndescription = "x"\ncount = 2\nseed = 0\n[ranges]\n'
                 "mass_scale = [1, 1]\npower_scale = [1, 1]\nrated_speed_scale = [1, 1]\n"
                 'torque_curves = ["di-diesel"]\nconverter_eta1 = [0.86, 0.86]\nconverter_i1 = [0.83, 0.83]\n'
                 "converter_kh0 = [2.5, 2.5]\nstall_speed_fraction = [0.8, 0.8]\nratio_spread_scale = [1, 1]\n"
                 "final_drive_scale = [1, 1]\nwheel_radius_scale = [1, 1]\nshift_ramp_s = [0.3, 0.3]\n"
                 "lockup_engage_s = [0.3, 0.3]\nfinal_drive_load_exponent = [1, 1]\n")
    on = gym.make("tcenv/Acceleration-v6", config={"vehicles": str(p), "random_follow_vehicle": True}).unwrapped
    off = gym.make("tcenv/Acceleration-v6", config={"vehicles": str(p)}).unwrapped
    assert on.fleet.draw_scales(0) == pytest.approx((1.0, 1.0), rel=1e-9)
    for seed in range(20):
        on.reset(seed=seed)
        off.reset(seed=seed)
        a, b = on.scenario, off.scenario
        assert (a.grade_pct, a.soil, a.start_gear) == pytest.approx((b.grade_pct, b.soil, b.start_gear))
        assert (a.start_speed_kmh, a.target_speed_kmh, a.payload_kg) == pytest.approx(
            (b.start_speed_kmh, b.target_speed_kmh, b.payload_kg), rel=1e-9, abs=1e-9)
