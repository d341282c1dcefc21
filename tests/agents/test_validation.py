"""The validation set: drawn from the training distribution of the env config, the same every time."""

import pytest

from agents.rl.validation import VALIDATION_SIZE, validation_scenarios
from tcenv.envs.config import V1_DEFAULTS, env_config


def test_the_validation_set_lies_in_v1s_training_ranges_and_is_fixed():
    cfg = env_config({}, 1)
    a, b = validation_scenarios(cfg), validation_scenarios(cfg)
    assert a == b and len(a) == VALIDATION_SIZE
    assert len({s.name for s in a}) == VALIDATION_SIZE  # one benchmark record per scenario
    lo, hi = V1_DEFAULTS["random_grade_pct"]
    assert all(lo <= s.grade_pct <= hi for s in a)
    assert {s.soil for s in a} == set(V1_DEFAULTS["random_soils"])
    assert all(0.0 <= s.payload_kg <= V1_DEFAULTS["random_payload_kg"][1] for s in a)
    assert all(s.start_speed_kmh < s.target_speed_kmh <= V1_DEFAULTS["random_target_speed_kmh"][1] for s in a)
    # about half the starts at rest (v1's standing-start probability 0.5)
    standing = sum(s.start_speed_kmh == 0.0 for s in a) / len(a)
    assert 0.35 < standing < 0.65
    # a smaller set is the start of the same draw, another seed another draw
    assert validation_scenarios(cfg, size=32) == a[:32]
    assert validation_scenarios(cfg, seed=7, size=32) != a[:32]


def test_a_fixed_scenario_config_has_no_validation_set():
    with pytest.raises(ValueError, match="randomize"):
        validation_scenarios(env_config({"randomize": False}, 1))


def test_with_many_vehicles_the_sets_draw_a_vehicle_then_its_scenarios():
    from agents.rl.validation import (
        FLEET_TEST_SIZE,
        FLEET_VALIDATION_SIZE,
        SCENARIOS_PER_VEHICLE,
        evaluation_set,
        fresh_test_set,
    )
    from tcenv.analysis.vehicle_draw import vehicle_set_members
    from tcenv.config.presets import load_preset
    from tcenv.config.vehicle_sets import load_vehicle_set

    cfg = env_config({}, 4)
    a, b = evaluation_set(cfg), evaluation_set(cfg)
    assert a == b and len(a) == FLEET_VALIDATION_SIZE and a.name == "validation"
    groups = a.groups()
    # a vehicle drawn again (with replacement) brings its next SCENARIOS_PER_VEHICLE scenarios
    assert all(len(idx) % SCENARIOS_PER_VEHICLE == 0 for _, idx in groups)
    members = {m.config.name: m.config for m in vehicle_set_members(load_vehicle_set("train"), load_preset(cfg.preset))}
    for vehicle, idx in groups:  # training vehicles, and each scenario reachable on its own vehicle's draw
        assert members[vehicle.name] == vehicle
        assert all(a.scenarios[i].target_speed_kmh <= 80.0 for i in idx)
    test = fresh_test_set(cfg)
    assert len(test) == FLEET_TEST_SIZE and {s.name for s in test.scenarios}.isdisjoint(s.name for s in a.scenarios)
    assert [s.grade_pct for s in test.scenarios[:8]] != [s.grade_pct for s in a.scenarios[:8]]
    with pytest.raises(ValueError, match="from evaluation_set"):
        validation_scenarios(cfg)


def test_a_training_weight_of_the_targets_leaves_the_sets_as_they_are():
    """``random_target_distribution = "log-uniform"`` weighs a run's draws, not the task: the validation and test
    sets of v3 (one vehicle) and v6 (many) are those of uniform targets, scenario for scenario."""
    from agents.rl.validation import evaluation_set, fresh_test_set

    for version, size in ((3, 16), (6, 8)):
        uniform, weighted = env_config({}, version), env_config({"random_target_distribution": "log-uniform"}, version)
        assert evaluation_set(weighted, size=size) == evaluation_set(uniform, size=size)
        if version == 3:
            assert validation_scenarios(weighted, size=size) == validation_scenarios(uniform, size=size)
            assert fresh_test_set(weighted).scenarios[:size] == fresh_test_set(uniform).scenarios[:size]


def test_another_validation_set_is_the_one_its_overrides_give_the_env_and_joins_in_order():
    """``--also-validate``'s set: the run's config with the overrides on top draws what ``gym.make`` of them does
    (the set ``--validate --config`` runs), and the joined set keeps every scenario with its own vehicle."""
    from agents.rl.validation import EvaluationSet, evaluation_set, set_label, with_overrides
    from tcenv.config.fields import ConfigError

    own = env_config({}, 6)
    wide = {"vehicles": "train-wide", "random_follow_vehicle": True}
    other = with_overrides(own, wide)
    assert other == env_config(wide, 6) and own.vehicles == "train"  # the run's own config is left as it was
    assert (set_label(own), set_label(other), set_label(env_config({}, 1))) == ("train", "train-wide", "paper-14t")
    a, b = evaluation_set(own, size=8), evaluation_set(other, size=8)
    joined = EvaluationSet.joined("validation", [a, b])
    assert joined.scenarios == a.scenarios + b.scenarios and joined.vehicles == a.vehicles + b.vehicles
    assert {v.name for v, _ in joined.groups()} == {v.name for v in a.vehicles} | {v.name for v in b.vehicles}
    assert (joined.limits == [s.time_limit_s for s in a.scenarios + b.scenarios]).all()
    c = evaluation_set(own, size=3)
    assert EvaluationSet.parts([a, b, c]) == [slice(0, 8), slice(8, 16), slice(16, 19)]
    three = EvaluationSet.joined("validation", [a, b, c])
    assert [three.scenarios[part] for part in EvaluationSet.parts([a, b, c])] == [a.scenarios, b.scenarios,
                                                                                  c.scenarios]
    with pytest.raises(ConfigError, match=r"'env\.vehicle'; did you mean 'vehicles'"):  # an unknown key names itself
        with_overrides(own, {"vehicle": "train-wide"})
