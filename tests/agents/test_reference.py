"""The reference (agents.search.reference): its neighbourhood, its replay, and that it never loses to a seed."""

import json

import numpy as np
import pytest

from agents.baselines.paper import PaperPolicy
from agents.registry import POLICIES, make_policy
from agents.search.reference import NOT_SEEDS, ReferencePolicy, candidates, seed_names
from tcenv.config.presets import load_preset
from tcenv.config.scenario import Scenario
from tcenv.sim.run import accelerate, replay
from tcenv.sim.simulator import Simulator

SCENARIOS = [Scenario(name="flat-0-30", target_speed_kmh=30.0),
             Scenario(name="grade8-0-20", grade_pct=8.0, target_speed_kmh=20.0)]


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TCENV_CACHE_DIR", str(tmp_path))
    return tmp_path


def _sequence() -> np.ndarray:
    c = np.zeros((30, 3))
    c[:, 2] = 1.0
    c[:, 0] = 1.0
    c[10:, 0] = 2.0
    c[20:, 1] = 1.0
    return c


def test_candidates_move_each_change_and_add_the_finish_line_moves():
    base = _sequence()
    cands = candidates(base, end=29, max_shift=2, finish_periods=5)
    keys = {c.tobytes() for c in cands}
    assert len(keys) == len(cands)  # no duplicates
    assert all(not np.array_equal(c, base) for c in cands)
    upshift_at = {int(np.nonzero(c[:, 0] == 2.0)[0][0]) for c in cands if np.any(c[:, 0] == 2.0)}
    assert {8, 9, 11, 12} <= upshift_at  # the 1-2 upshift moved by 1 and 2 periods either way
    lockup_at = {int(np.nonzero(c[:, 1] == 1.0)[0][0]) for c in cands if np.any(c[:, 1] == 1.0)}
    assert {18, 19, 21, 22} <= lockup_at
    assert any(np.all(c[:, 0] == np.where(np.arange(30) < 10, 1.0, 3.0)) for c in cands)  # 2nd gear skipped
    # every change of the last periods: engaged or released from there to the end
    assert any(np.all(c[25:, 1] == 0.0) and np.all(c[20:25, 1] == 1.0) for c in cands)


@pytest.mark.parametrize("protections", [False, True])
def test_replay_of_a_run_gives_its_times_to_the_bit(protections):
    cfg = load_preset("paper-14t")
    run = accelerate(PaperPolicy(), SCENARIOS, preset=cfg, protections=protections)
    sim = Simulator(cfg, n=len(SCENARIOS), protections=protections)
    times, _ = replay(sim, SCENARIOS, run.commands)
    np.testing.assert_array_equal(times, run.target_time)


def test_seeds_are_every_registered_policy_but_itself():
    assert set(seed_names()) == set(POLICIES) - {"reference"} == set(POLICIES) - NOT_SEEDS
    with pytest.raises(ValueError, match="seeds \\['reference', 'papr'\\] are not allowed"):
        ReferencePolicy(seeds=["paper", "reference", "papr"])


@pytest.mark.parametrize("protections", [False, True])
def test_never_slower_than_its_seeds_and_replays_its_own_time(cache, protections):
    cfg = load_preset("paper-14t")
    ref = ReferencePolicy(seeds=["paper", "tractive-envelope"], max_rounds=4)
    results = ref.solve_many(cfg, SCENARIOS, protections=protections)
    for r in results:
        seeds = [t for t in r.seeds.values() if t is not None]
        assert r.time_s is not None and r.time_s <= min(seeds)
        assert r.start in ("paper", "tractive-envelope")
    # the paper's schedule leaves time on the table: the local search finds some of it
    assert results[0].time_s < results[0].seeds["paper"]
    # as a policy, through the simulator: the searched times, read back from the cache
    files = sorted((cache / "reference").glob("*.json"))
    assert len(files) == len(SCENARIOS)
    assert sorted(ref.cache_files()) == [f"reference/{f.name}" for f in files]  # for a distributed benchmark
    run = accelerate(ReferencePolicy(seeds=["paper", "tractive-envelope"], max_rounds=4), SCENARIOS, preset=cfg,
                     protections=protections)
    np.testing.assert_array_equal(run.target_time, [r.time_s for r in results])


def test_cache_key_follows_the_rules_and_the_seeds(cache):
    cfg = load_preset("paper-14t")
    sc = SCENARIOS[:1]
    ReferencePolicy(seeds=["paper"], max_rounds=1).solve_many(cfg, sc)
    ReferencePolicy(seeds=["paper"], max_rounds=1).solve_many(cfg, sc, protections=True)
    ReferencePolicy(seeds=["paper", "shift-map"], max_rounds=1).solve_many(cfg, sc)
    files = list((cache / "reference").glob("*.json"))
    assert len(files) == 3
    assert {tuple(sorted(json.loads(f.read_text())["seeds"])) for f in files} == {("paper",), ("paper", "shift-map")}


def test_registered_and_reported_as_such():
    assert isinstance(make_policy("reference"), ReferencePolicy)


def test_a_scenario_no_seed_reaches_is_replayed_as_the_furthest_run(cache):
    cfg = load_preset("paper-14t")
    steep = Scenario(name="wall", grade_pct=60.0, target_speed_kmh=20.0, time_limit_s=8.0)
    scenarios = [SCENARIOS[0], steep]
    ref = ReferencePolicy(seeds=["paper", "tractive-envelope"], max_rounds=2)
    results = ref.solve_many(cfg, scenarios)
    assert results[1].time_s is None and all(t is None for t in results[1].seeds.values())
    assert results[0].time_s is not None
    run = accelerate(ReferencePolicy(seeds=["paper", "tractive-envelope"], max_rounds=2), scenarios, preset=cfg)
    assert run.reached.tolist() == [True, False]
    assert run.target_time[0] == results[0].time_s
