"""Rule-based policies, the oracle, policy specs and shift maps."""

import textwrap

import numpy as np
import pytest

from agents.baselines.paper import PaperPolicy
from agents.baselines.shift_map import ShiftMapPolicy
from agents.registry import make_policy
from agents.schedule import SchedulePolicy
from agents.search.oracle import SEED_POLICIES, OraclePolicy
from tcenv.config import ConfigError, load_preset
from tcenv.config.scenario import Scenario
from tcenv.sim.run import accelerate

SMALL = [Scenario(name="flat-0-30", target_speed_kmh=30.0), Scenario(name="grade12-0-18", grade_pct=12.0,
                                                                    target_speed_kmh=18.0)]


def test_paper_policy_reproduces_the_simulate_run():
    single = accelerate(PaperPolicy(), Scenario(target_speed_kmh=80.0))
    via_registry = accelerate(make_policy("paper"), [Scenario(target_speed_kmh=80.0), *SMALL])
    assert via_registry.target_time[0] == single.target_time[0]  # bitwise, batched or not
    # the paper's sequence: converter in 1st gear, then lock-up, then upshifts at 2300 rpm with lock-up kept
    cmd = single.commands[:, 0, :]
    first_lock = int(np.nonzero(cmd[:, 1] == 1)[0][0])
    first_up = int(np.nonzero(cmd[:, 0] > 1)[0][0])
    assert first_lock <= first_up and np.all(cmd[first_lock:, 1] == 1) and np.all(cmd[:, 2] == 1.0)
    rpm_at_up = single.trace["engine_speed"][first_up, 0] * 30 / np.pi
    assert 2300 <= rpm_at_up < 2300 + 150


@pytest.mark.parametrize("name", ["paper", "rpm-threshold", "shift-map", "tractive-optimal", "tractive-envelope",
                                  "envelope-search", "random"])
def test_every_rule_based_policy_runs(name):
    res = accelerate(make_policy(name), SMALL)
    assert res.commands.shape[1:] == (2, 3)
    if name != "random":
        assert all(r == "target" for r in res.end_reason)


def test_tractive_optimal_uses_the_scenario_mass():
    pol = make_policy("tractive-optimal")
    accelerate(pol, [Scenario(target_speed_kmh=30.0), Scenario(payload_kg=8000.0, target_speed_kmh=30.0)])
    assert pol.upshift_kmh[0, 0] != pol.upshift_kmh[1, 0]


def test_envelope_lets_the_converter_work_after_the_upshift_on_a_climb():
    """On 10 % the converter in 2nd gear out-pulls the locked 2nd until the engine speed recovers, which
    the adjacent-locked-gear rule of tractive-optimal cannot do (a physics fact of the preset, not luck)."""
    hill = Scenario(name="grade10-0-30", grade_pct=10.0, target_speed_kmh=30.0)
    env, opt = make_policy("tractive-envelope"), make_policy("tractive-optimal")
    res_e, res_o = accelerate(env, hill), accelerate(opt, hill)
    assert env.lockup_kmh[0, 1] > env.upshift_kmh[0, 0]  # 2nd gear starts on the converter
    assert res_e.target_time[0] < 0.9 * res_o.target_time[0]
    cmd = res_e.commands[:, 0, :]
    in_second = cmd[:, 0] == 2
    assert np.any(in_second & (cmd[:, 1] == 0)) and np.any(in_second & (cmd[:, 1] == 1))


def test_envelope_search_is_never_slower_than_the_envelope():
    search = make_policy("envelope-search")
    res_s = accelerate(search, SMALL)
    res_e = accelerate(make_policy("tractive-envelope"), SMALL)
    assert np.all(res_s.target_time <= res_e.target_time + 1e-9)
    np.testing.assert_allclose(search.times_s, res_s.target_time, rtol=0, atol=1e-9)  # its own runs, replayed


def test_oracle_is_never_slower_than_the_schedule_policies(tmp_path, monkeypatch):
    monkeypatch.setenv("TCENV_CACHE_DIR", str(tmp_path))
    oracle = OraclePolicy(popsize=5, maxiter=4, progress=False)
    res_o = accelerate(oracle, SMALL)
    for make in SEED_POLICIES:
        res = accelerate(make(), SMALL)
        for k in range(len(SMALL)):
            assert res_o.reached[k]
            if res.reached[k]:
                assert res_o.target_time[k] <= res.target_time[k] + 1e-9, (make, k)
    # the result is cached per preset and scenario: a second oracle reads it
    assert len(list((tmp_path / "oracle").glob("*.json"))) == len(SMALL)
    again = OraclePolicy(popsize=5, maxiter=4, progress=False)
    res_2 = accelerate(again, SMALL)
    np.testing.assert_array_equal(res_2.target_time, res_o.target_time)
    assert again.results[0].evaluations == oracle.results[0].evaluations


def test_schedule_policy_batches_different_schedules():
    pol = SchedulePolicy([10.0, 15.0], [[18, 36, 48, 68, 90], [25, 40, 60, 80, 99]])
    res = accelerate(pol, [Scenario(target_speed_kmh=30.0)] * 2)
    assert res.target_time[0] != res.target_time[1]


def test_user_policy_from_module_path(tmp_path, monkeypatch):
    (tmp_path / "my_shift_policies.py").write_text(textwrap.dedent("""
        import numpy as np
        from agents.base import Policy

        class HoldSecond(Policy):
            name = "hold-second"
            def act(self, readout):
                n = readout.speed.size
                gear = np.where(readout.speed_kmh > 15, 2.0, 1.0)
                return np.column_stack([gear, (readout.speed_kmh > 12).astype(float), np.ones(n)])
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    pol = make_policy("my_shift_policies:HoldSecond")
    res = accelerate(pol, SMALL[0])
    assert res.end_reason == ["target"] and res.shifts[0] == 1


def test_user_shift_map_from_file(tmp_path):
    text = (ShiftMapPolicy().path).read_text().replace('"1-2" = [8.0, 12.0, 18.0]', '"1-2" = [8.0, 12.0, 20.0]')
    path = tmp_path / "late.toml"
    path.write_text(text)
    late = accelerate(make_policy(str(path)), SMALL[0])
    default = accelerate(make_policy("shift-map"), SMALL[0])
    assert late.end_reason == ["target"] and late.target_time[0] != default.target_time[0]


@pytest.mark.parametrize("spec,match", [
    ("papr", "unknown"),
    ("no_such_module_xyz:Policy", "cannot import"),
    ("agents.baselines.paper:NoSuchThing", "no attribute"),
    ("agents.baselines.paper:np", "not a policy"),
    ("missing_map.toml", "not found"),
])
def test_bad_policy_specs(spec, match):
    with pytest.raises(ValueError, match=match):
        make_policy(spec)


@pytest.mark.parametrize("edit,match", [
    (lambda t: t.replace('"1-2" = [8.0, 12.0, 18.0]', '"1-2" = [8.0, 12.0]'), "list of 3 speeds"),
    (lambda t: t.replace('"2-1" = [5.0, 7.0, 10.0]', '"2-1" = [9.0, 13.0, 20.0]'), "below upshift"),
    (lambda t: t.replace("[upshift]", "[upshfit]"), "unknown key 'upshfit'"),
    (lambda t: t.replace('"1-2" =', '"1-3" ='), "unknown key"),
    (lambda t: t.replace("throttle = [0.0, 0.5, 1.0]", "throttle = [0.0, 0.5"), "malformed TOML"),
])
def test_malformed_shift_maps_get_clear_errors(tmp_path, edit, match):
    path = tmp_path / "bad.toml"
    path.write_text(edit(ShiftMapPolicy().path.read_text()))
    with pytest.raises(ConfigError, match=match):
        ShiftMapPolicy(path)


def test_with_mass_keeps_the_rest():
    d = load_preset("paper-14t").build()
    heavy = d.with_mass(20000.0)
    assert heavy.body.mass == 20000.0 and heavy.engine is d.engine
