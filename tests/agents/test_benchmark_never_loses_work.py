"""The benchmark never throws finished work away: skipped policies, records on disk as they finish, --resume."""

import json
import textwrap

import jsonschema
import pytest

from agents.benchmark import RESULTS_SCHEMA, RecordStore, run_benchmark, run_key
from agents.registry import make_policy
from tcenv.cli import main
from tcenv.config.suites import load_suite

SUITE = """
name = "tiny"
version = "1"
preset = "paper-14t"

[[scenario]]
name = "flat-0-20"
target_speed_kmh = 20.0

[[scenario]]
name = "hill-0-12"
grade_pct = 15.0
target_speed_kmh = 12.0
"""

POLICIES = '''
import numpy as np
from agents.baselines.paper import PaperPolicy

CALLS = {"n": 0}


class Counting(PaperPolicy):
    """The paper policy, counting its act() calls (a resumed run must not call it)."""

    def act(self, readout):
        CALLS["n"] += 1
        return super().act(readout)


class Crashing(PaperPolicy):
    def act(self, readout):
        raise RuntimeError("boom")


class FlatOnly(PaperPolicy):
    def incompatibility(self, config, protections):
        return None if not protections else "drives without the TCU protections only"
'''


def run_key_of(spec, suite_path):
    return run_key(load_suite(suite_path), "paper-14t", False, spec, make_policy(spec))


@pytest.fixture
def tiny(tmp_path, monkeypatch):
    (tmp_path / "tiny.toml").write_text(SUITE)
    (tmp_path / "bench_test_policies.py").write_text(textwrap.dedent(POLICIES))
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path / "tiny.toml"


def test_ppo_of_one_preset_drives_another_zero_shot(tiny):
    pytest.importorskip("stable_baselines3")
    # a model reads the vehicle it drives (its observation is normalised by that vehicle's rated speed and
    # mass): on another preset it runs, its times being its zero-shot result
    res = run_benchmark(load_suite(tiny), ["paper", "ppo", "tractive-optimal"], preset="fmtv")
    assert res.policies == ["paper", "ppo", "tractive-optimal"] and res.skipped == []
    assert len(res.records) == 3 * 2
    doc = res.to_json()
    jsonschema.validate(doc, RESULTS_SCHEMA)
    assert doc["skipped"] == [] and "| ppo |" in res.leaderboard()


def test_the_v1_model_needs_the_protections_and_the_v0_model_runs_under_them(tiny):
    pytest.importorskip("stable_baselines3")
    res = run_benchmark(load_suite(tiny), ["ppo", "ppo-v1"])
    assert res.policies == ["ppo"]
    assert res.skipped == [{"policy": "ppo-v1", "reason": "the model was trained with the TCU protections, the "
                                                          "run has none (tcenv bench --protections)"}]
    res = run_benchmark(load_suite(tiny), ["ppo", "ppo-v1"], protections=True)
    assert res.policies == ["ppo", "ppo-v1"] and res.skipped == []
    assert all(r["reached"] for r in res.records)


def test_a_policy_incompatible_with_the_rules_is_skipped(tiny):
    res = run_benchmark(load_suite(tiny), ["paper", "bench_test_policies:FlatOnly"], protections=True)
    assert res.policies == ["paper"]
    assert res.skipped == [{"policy": "bench_test_policies:FlatOnly",
                            "reason": "drives without the TCU protections only"}]


def test_a_crash_in_one_policy_keeps_the_others(tiny, tmp_path):
    store = RecordStore(tmp_path / "out" / "records.jsonl")
    res = run_benchmark(load_suite(tiny), ["paper", "bench_test_policies:Crashing", "shift-map"], store=store)
    assert res.policies == ["paper", "shift-map"]
    assert res.skipped[0]["policy"] == "bench_test_policies:Crashing"
    assert "RuntimeError: boom" in res.skipped[0]["reason"]
    lines = [json.loads(x) for x in (tmp_path / "out" / "records.jsonl").read_text().splitlines()]
    assert [x["key"]["policy"] for x in lines] == ["paper", "shift-map"]


def test_records_are_on_disk_when_a_run_is_interrupted(tiny, tmp_path):
    """Ctrl-C during the second policy: the first one's records are already written."""
    import bench_test_policies

    class Interrupt(bench_test_policies.PaperPolicy):
        def act(self, readout):
            raise KeyboardInterrupt

    bench_test_policies.Interrupt = Interrupt
    path = tmp_path / "out" / "records.jsonl"
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(load_suite(tiny), ["tractive-optimal", "bench_test_policies:Interrupt"],
                      store=RecordStore(path))
    lines = [json.loads(x) for x in path.read_text().splitlines()]
    assert len(lines) == 1 and lines[0]["key"]["policy"] == "tractive-optimal"
    assert len(lines[0]["records"]) == 2


def test_resume_reuses_records_under_an_equal_key_only(tiny, tmp_path):
    import bench_test_policies

    path = tmp_path / "out" / "records.jsonl"
    spec = "bench_test_policies:Counting"
    first = run_benchmark(load_suite(tiny), [spec, "paper"], store=RecordStore(path))
    calls = bench_test_policies.CALLS["n"]
    assert calls > 0
    again = run_benchmark(load_suite(tiny), [spec, "paper"], store=RecordStore(path, resume=True))
    assert bench_test_policies.CALLS["n"] == calls  # nothing ran again
    assert again.records == first.records and again.runs == {}
    # other rules: a different key, so it runs
    run_benchmark(load_suite(tiny), [spec], protections=True, store=RecordStore(path, resume=True))
    assert bench_test_policies.CALLS["n"] > calls
    # without --resume the store starts afresh with its first record
    before = path.read_text()
    fresh = RecordStore(path)
    assert path.read_text() == before and fresh.get(run_key_of(spec, tiny)) is None
    run_benchmark(load_suite(tiny), ["paper"], store=fresh)
    assert [json.loads(x)["key"]["policy"] for x in path.read_text().splitlines()] == ["paper"]


def test_cli_resume_writes_the_same_leaderboard(tiny, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TCENV_CACHE_DIR", str(tmp_path / "cache"))
    out = tmp_path / "bench"
    args = ["bench", "--suite", str(tiny), "--policies", "paper,shift-map", "--out", str(out), "--no-progress"]
    assert main(args) == 0
    board = (out / "leaderboard.md").read_text()
    assert main([*args, "--resume"]) == 0
    assert (out / "leaderboard.md").read_text() == board
    assert (out / "records.jsonl").read_text().count("\n") == 2


def test_cli_protections_run_every_policy_under_the_rules(tiny, tmp_path, monkeypatch):
    monkeypatch.setenv("TCENV_CACHE_DIR", str(tmp_path / "cache"))
    out = tmp_path / "bench"
    assert main(["bench", "--suite", str(tiny), "--policies", "paper,shift-map", "--out", str(out), "--no-progress",
                 "--protections"]) == 0
    doc = json.loads((out / "results.json").read_text())
    assert doc["protections"] is True and doc["skipped"] == []
    assert "TCU protections on" in (out / "leaderboard.md").read_text()
    plain = run_benchmark(load_suite(tiny), ["paper", "shift-map"])
    # the paper schedule never asks for what the protections refuse on these scenarios: same times
    assert [r["time_s"] for r in doc["records"]] == [r["time_s"] for r in plain.records]
