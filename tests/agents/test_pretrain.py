"""The warm start's demonstrations: the teacher's own runs, and DAgger labels in states a student reaches."""

import numpy as np

from agents.rl.pretrain import Demonstrator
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
