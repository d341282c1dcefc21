"""The warm start's demonstrations: the teacher's own runs, and DAgger labels in states a student reaches."""

import numpy as np
import torch
from stable_baselines3 import PPO

from agents.rl.pretrain import Demonstrator, behaviour_clone
from agents.rl.sb3_vec_env import NativeVecEnv
from tcenv.envs.actions import LOCKUP_ENGAGE, LOCKUP_HOLD, LOCKUP_RELEASE
from tcenv.envs.config import EnvConfig
from tcenv.units import M_S_TO_KMH

CONFIG = EnvConfig.from_mapping({"randomize": True, "random_grade_pct": [0.0, 5.0], "random_soils": ["road"],
                                 "random_payload_kg": [0.0, 0.0], "random_target_speed_kmh": [40.0, 60.0],
                                 "random_standing_start_probability": 1.0})


def test_a_student_that_copies_the_teacher_reproduces_its_run():
    demo = Demonstrator("paper", CONFIG, 3, seed=0)
    obs, act = demo.rollout()
    teacher_times = demo.times_s.copy()
    assert obs.shape == (len(act), 18) and np.all(np.isfinite(teacher_times))

    def copycat(o):
        ro = demo.core.sim.readout()
        u = demo.teacher.act(ro)
        return np.column_stack([u[:, 0] - ro.target_gear + 1, u[:, 1], np.round(u[:, 2] * 10)])

    obs2, act2 = demo.rollout(copycat)
    np.testing.assert_array_equal(obs2, obs)
    np.testing.assert_array_equal(act2, act)
    np.testing.assert_array_equal(demo.times_s, teacher_times)


def test_dagger_labels_are_the_teachers_rule_in_the_students_states():
    """A student that never leaves 1st gear (lock-up from 20 km/h) runs the engine up to the governor;
    the paper's rule, applied to the states it reaches, says: lock up above its lock-up speed (about
    18 km/h here) and shift up once locked with the engine at its rated 2300 rpm."""
    demo = Demonstrator("paper", CONFIG, 3, seed=0)

    def first_gear_only(o):
        return np.column_stack([np.ones(len(o)), o[:, 0] * 30 * M_S_TO_KMH >= 20.0, np.full(len(o), 10)]).astype(int)

    obs, act = demo.rollout(first_gear_only)
    v_kmh = obs[:, 0] * 30 * M_S_TO_KMH
    in_first = (obs[:, 5] == 0.0) & (obs[:, 6] == 0.0)
    locked_at_rated = in_first & (obs[:, 8] >= 1.0) & (obs[:, 1] >= 1.0 + 1e-6)
    assert np.any(locked_at_rated) and np.all(act[locked_at_rated, 0] == 2)
    assert np.all(act[in_first & (obs[:, 1] < 0.95), 0] == 1)  # below rated: hold
    assert np.all(act[v_kmh >= 20.0, 1] == 1) and np.all(act[v_kmh <= 15.0, 1] == 0)
    assert np.all(np.isnan(demo.times_s))  # 1st gear alone never reaches 40-60 km/h


def test_relative_lockup_labels_are_the_teachers_commands_as_changes():
    """With ``lockup_action = "relative"`` the teacher's 0/1 lock-up commands are recorded as release /
    hold / engage from the latest command; a student that replays those labels drives the teacher's run."""
    cfg = CONFIG.replace(lockup_action="relative")
    absolute = Demonstrator("paper", CONFIG, 3, seed=0)
    obs_abs, act_abs = absolute.rollout()
    demo = Demonstrator("paper", cfg, 3, seed=0)
    obs, act = demo.rollout()
    teacher_times = demo.times_s.copy()
    np.testing.assert_array_equal(obs, obs_abs)
    np.testing.assert_array_equal(teacher_times, absolute.times_s)
    # the paper's rule locks up once per run and keeps it: one engagement in each run, the rest holds
    assert np.sum(act[:, 1] == LOCKUP_ENGAGE) == 3 and not np.any(act[:, 1] == LOCKUP_RELEASE)
    assert np.all(act[act_abs[:, 1] == 0, 1] == LOCKUP_HOLD)
    np.testing.assert_array_equal(act[:, [0, 2]], act_abs[:, [0, 2]])

    def replay(o):
        ro = demo.core.sim.readout()
        u = demo.teacher.act(ro)
        return np.column_stack([u[:, 0] - ro.target_gear + 1, u[:, 1] - ro.lockup_command + 1,
                                np.round(u[:, 2] * 10)])

    obs2, act2 = demo.rollout(replay)
    np.testing.assert_array_equal(obs2, obs)
    np.testing.assert_array_equal(act2, act)
    np.testing.assert_array_equal(demo.times_s, teacher_times)


def test_a_lockup_event_weighs_like_a_shift_in_the_clone():
    """One engagement among holds: weighted as an event, the clone gives it a higher probability in its
    own state than unweighted."""
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(400, 18)).astype(np.float32)
    act = np.tile([1, LOCKUP_HOLD, 10], (400, 1))
    act[obs[:, 0] > 2.0, 1] = LOCKUP_ENGAGE  # a few states, as rare as an engagement in a run
    p_engage = []
    for relative_lockup in (False, True):
        model = PPO("MlpPolicy", NativeVecEnv(1, config={"lockup_action": "relative"}, version=1), seed=0,
                    device="cpu")
        behaviour_clone(model, obs, act, epochs=20, seed=0, shift_weight=50.0, relative_lockup=relative_lockup)
        with torch.no_grad():
            dist = model.policy.get_distribution(torch.as_tensor(obs[act[:, 1] == LOCKUP_ENGAGE]))
            p_engage.append(float(dist.distribution[1].probs[:, LOCKUP_ENGAGE].mean()))
    assert p_engage[1] > p_engage[0] + 0.2
