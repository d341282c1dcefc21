"""Rule-based policies, the oracle, policy specs and shift maps."""

import dataclasses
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


def test_tractive_optimal_never_upshifts_a_heavier_vehicle_earlier():
    """Adjacent locked gears g, g+1: a = (F - R)/(m + J), with a rotating inertia J larger in the lower gear.

    At the lighter vehicle's crossing (both surpluses F - R positive) F_g > F_(g+1), and
    d/dm [(F_g - R)(m + J_(g+1)) - (F_(g+1) - R)(m + J_g)] = (F_g - F_(g+1)) + (dR/dm)(J_g - J_(g+1)) > 0
    (dR/dm = g (sin + f cos) >= 0 uphill): the heavier vehicle still prefers the lower gear there, so its
    upshift speeds are never lower; the inertia term makes the 1-2 speed strictly higher (a policy that
    ignores the payload gives equal speeds).
    """
    payloads = [0.0, 2000.0, 8000.0, 16000.0]
    for grade, soil in [(10.0, "road"), (0.0, "soft")]:
        pol = make_policy("tractive-optimal")
        accelerate(pol, [Scenario(grade_pct=grade, soil=soil, payload_kg=p, target_speed_kmh=5.0) for p in payloads])
        up = pol.upshift_kmh
        assert up.shape == (len(payloads), 5)
        assert np.all(np.diff(up, axis=0) >= 0.0), (grade, soil, up)
        assert np.all(np.diff(up[:, 0]) > 0.0), (grade, soil, up[:, 0])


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


def test_oracle_cache_files_are_what_it_wrote_and_the_key_follows_the_search(tmp_path, monkeypatch):
    import agents.search.oracle as oracle_module

    monkeypatch.setenv("TCENV_CACHE_DIR", str(tmp_path))
    oracle = OraclePolicy(popsize=3, maxiter=2, progress=False)
    accelerate(oracle, SMALL)
    files = oracle.cache_files()  # what a Ray worker hands back to the driver
    assert sorted(files) == sorted(f"oracle/{p.name}" for p in (tmp_path / "oracle").glob("*.json"))
    assert all((tmp_path / rel).read_text() == text for rel, text in files.items())
    config, sc = load_preset("paper-14t"), SMALL[0]
    key = oracle._key(config, sc, 0.005)
    assert oracle._key(config, sc, 0.005, protections=True) != key  # other rules, another search
    assert OraclePolicy(popsize=4)._key(config, sc, 0.005) != key  # other settings
    monkeypatch.setattr(oracle_module, "SEARCH_VERSION", "9.9.9")
    assert oracle._key(config, sc, 0.005) != key  # new numerics or search: searched again


def test_batched_oracle_searches_equal_separate_ones():
    """Searches run side by side (one batched run per generation) give what each gives alone, bit for bit.

    The scenarios differ in time limits and lengths, so vehicles of a short search keep being stepped while
    a long one runs; none of that may reach a result.
    """
    scen = [*SMALL, Scenario(name="grade25-soft-0-10", grade_pct=25.0, soil="soft", target_speed_kmh=10.0,
                             time_limit_s=30.0)]
    config = load_preset("paper-14t")
    oracle = OraclePolicy(popsize=3, maxiter=3, use_cache=False, progress=False)
    together = oracle.solve_many(config, scen)
    alone = [oracle.solve(config, sc) for sc in scen]
    assert together == alone
    assert len({r.time_s for r in together}) == len(scen)


LOCKUP = [[8.0, 0.0, 0.0, 0.0, 0.0, 0.0], [12.0, 22.0, 0.0, 0.0, 0.0, 0.0], [np.inf, 14.0, 24.0, 0.0, 0.0, 0.0]]
UPSHIFT = [[12.0, 25.0, 40.0, 55.0, 70.0], [15.0, 30.0, 45.0, 60.0, 75.0], [18.0, 28.0, 38.0, 50.0, 62.0]]
THREE = [Scenario(target_speed_kmh=80.0), Scenario(payload_kg=5000.0, target_speed_kmh=80.0),
         Scenario(grade_pct=3.0, target_speed_kmh=55.0)]


def upshift_events(commands, speed_kmh):
    """(gear before, speed the period before, speed at the command) of every change of the gear command."""
    return [(int(commands[k - 1, 0]), speed_kmh[k - 1], speed_kmh[k]) for k in range(1, len(commands))
            if commands[k, 0] != commands[k - 1, 0]]


def test_schedule_policy_batch_equals_each_vehicle_alone():
    batch = accelerate(SchedulePolicy(LOCKUP, UPSHIFT), THREE)
    for i, sc in enumerate(THREE):
        alone = accelerate(SchedulePolicy(LOCKUP[i], UPSHIFT[i]), sc)
        steps = alone.commands.shape[0]
        np.testing.assert_array_equal(batch.commands[:steps, i], alone.commands[:, 0])
        for name in ("time", "speed", "engine_speed", "gear", "lockup_fraction"):
            np.testing.assert_array_equal(batch.trace[name][:steps + 1, i], alone.trace[name][:, 0], err_msg=name)
        assert batch.target_time[i] == alone.target_time[0]


def test_schedule_policy_shifts_and_locks_at_its_speeds():
    """Upshift g -> g+1 in the first control period at or above ``upshift_kmh[g-1]``; lock-up engaged exactly
    where the speed is at or above the lock-up speed of the commanded gear (inf: never)."""
    res = accelerate(SchedulePolicy(LOCKUP, UPSHIFT), THREE)
    assert res.end_reason == ["target"] * 3
    v = res.trace["speed"] * 3.6
    for i in range(3):
        cmd = res.commands[:, i]
        events = upshift_events(cmd, v[:, i])
        n_up = int(np.sum(np.asarray(UPSHIFT[i]) <= v[:-1, i].max()))  # speeds the policy saw
        assert [g for g, _, _ in events] == list(range(1, n_up + 1))  # one gear at a time, never down
        for g, before, at in events:
            assert before < UPSHIFT[i][g - 1] <= at, (i, g, before, at)
        lock_at = np.asarray(LOCKUP[i])[cmd[:, 0].astype(int) - 1]
        np.testing.assert_array_equal(cmd[:, 1], (v[:-1, i] >= lock_at).astype(float))
        assert np.all(cmd[:, 2] == 1.0)
    assert np.all(res.commands[:, 2, 1][res.commands[:, 2, 0] == 1] == 0.0)  # inf: converter all through 1st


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


USER_MAP = textwrap.dedent("""
    name = "test-lines"
    throttle = [0.0, 1.0]
    [upshift]
    "1-2" = [6.0, 11.0]
    "2-3" = [12.0, 22.0]
    "3-4" = [18.0, 34.0]
    "4-5" = [26.0, 48.0]
    "5-6" = [36.0, 64.0]
    [downshift]
    "2-1" = [2.0, 4.0]
    "3-2" = [5.0, 8.0]
    "4-3" = [8.0, 12.0]
    "5-4" = [12.0, 18.0]
    "6-5" = [16.0, 26.0]
    [lockup.engage]
    "1" = [4.0, 7.0]
    "2" = [0.0, 0.0]
    "3" = [0.0, 0.0]
    "4" = [0.0, 0.0]
    "5" = [0.0, 0.0]
    "6" = [0.0, 0.0]
    [lockup.release]
    "1" = [2.0, 3.0]
    "2" = [0.0, 0.0]
    "3" = [0.0, 0.0]
    "4" = [0.0, 0.0]
    "5" = [0.0, 0.0]
    "6" = [0.0, 0.0]
""")


@pytest.mark.parametrize("throttle,target,upshifts,lockup", [
    (1.0, 75.0, [11.0, 22.0, 34.0, 48.0, 64.0], 7.0),  # the lines' full-throttle ends (make_policy's map)
    (0.5, 40.0, [8.5, 17.0, 26.0, 37.0], 5.5),  # half way between the two throttle points
])
def test_user_shift_map_shifts_at_its_lines(tmp_path, throttle, target, upshifts, lockup):
    path = tmp_path / "lines.toml"
    path.write_text(USER_MAP)
    pol = make_policy(str(path)) if throttle == 1.0 else ShiftMapPolicy(path, throttle=throttle)
    res = accelerate(pol, Scenario(target_speed_kmh=target))
    assert res.end_reason == ["target"]
    cmd, v = res.commands[:, 0], res.trace["speed"][:, 0] * 3.6
    events = upshift_events(cmd, v)
    assert [g for g, _, _ in events] == list(range(1, len(upshifts) + 1))  # every upshift, no downshift
    for (g, before, at), line in zip(events, upshifts, strict=True):
        assert before < line <= at, (g, line, before, at)  # within one control period of the line
    first_lock = int(np.nonzero(cmd[:, 1] == 1.0)[0][0])
    assert v[first_lock - 1] < lockup <= v[first_lock] and np.all(cmd[first_lock:, 1] == 1.0)
    assert np.all(cmd[:, 2] == throttle)


@pytest.mark.parametrize("period_s", [0.3, 1.0])
def test_random_policy_is_seeded_and_redraws_every_period(period_s):
    from agents.baselines.random_policy import RandomPolicy
    from tcenv.sim.simulator import Simulator

    dt, steps, n = 0.1, 60, 3
    every = round(period_s / dt)

    def commands(policy):
        """Commands at the control periods 0, dt, 2 dt, ... (readouts of a vehicle at rest, the clock moved on:
        the policy reads only the time; a real run of random commands soon stalls, and a stalled clock stops)."""
        sim = Simulator(n=n)
        sim.reset([Scenario(target_speed_kmh=150.0)] * n)
        policy.reset(sim)
        ro = sim.readout()
        return np.array([policy.act(dataclasses.replace(ro, time=np.full(n, k * dt))) for k in range(steps)])

    pol = RandomPolicy(seed=4, period_s=period_s)
    a = commands(pol)
    np.testing.assert_array_equal(commands(pol), a)  # reset re-seeds
    np.testing.assert_array_equal(commands(RandomPolicy(seed=4, period_s=period_s)), a)
    b = commands(RandomPolicy(seed=5, period_s=period_s))
    assert np.mean(np.any(a != b, axis=2)) > 0.5
    gear, lock = a[..., 0], a[..., 1]
    assert set(np.unique(gear)) == {1.0, 2.0, 3.0, 4.0, 5.0, 6.0} and set(np.unique(lock)) == {0.0, 1.0}
    assert np.all(a[..., 2] == 1.0)
    changed = np.any(a[1:] != a[:-1], axis=2)  # (steps - 1, n): the command differs from the period before
    k = np.arange(1, steps)
    assert not np.any(changed[k % every != 0])  # never between two draws
    assert np.all(np.any(changed[k % every == 0], axis=1))  # some vehicle's command changes at every draw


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
