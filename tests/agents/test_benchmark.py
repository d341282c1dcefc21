"""The benchmark: records, results.json schema, leaderboard and the CLI."""

import csv
import json

import jsonschema
import pytest

from agents.benchmark import RESULTS_SCHEMA, run_benchmark
from tcenv.cli import main
from tcenv.config import ConfigError
from tcenv.config.suites import available_suites, load_suite

SUITE = """
name = "tiny"
version = "3"
preset = "paper-14t"

[[scenario]]
name = "flat-0-25"
target_speed_kmh = 25.0

[[scenario]]
name = "hill-0-12"
grade_pct = 15.0
target_speed_kmh = 12.0
"""


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(SUITE)
    return path


def test_results_json_validates_against_schema(tiny, tmp_path):
    res = run_benchmark(load_suite(tiny), ["paper", "tractive-optimal", "random"])
    files = res.write(tmp_path / "out")
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    jsonschema.validate(data, RESULTS_SCHEMA)
    assert data["suite"] == "tiny" and data["suite_version"] == "3"
    assert len(data["records"]) == 3 * 2
    rows = list(csv.DictReader((tmp_path / "out" / "results.csv").open()))
    assert {r["policy"] for r in rows} == {"paper", "tractive-optimal", "random"}
    assert len(files) == 3
    md = res.leaderboard()
    assert "| policy | mean time s | gap to oracle (mean time) | mean per-scenario gap |" in md and "flat-0-25" in md


def test_schema_rejects_a_broken_record():
    good = {"suite": "x", "suite_version": "1", "tcenv_version": "0", "preset": "p", "summary": [],
            "records": [{"policy": "a", "scenario": "b", "time_s": 1.0, "reached": True, "shifts": 0, "fuel_kg": 0}]}
    jsonschema.validate(good, RESULTS_SCHEMA)
    bad = json.loads(json.dumps(good))
    bad["records"][0]["time_s"] = -1
    with pytest.raises(jsonschema.ValidationError, match="-1"):
        jsonschema.validate(bad, RESULTS_SCHEMA)


def test_bench_cli_writes_everything(tiny, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TCENV_CACHE_DIR", str(tmp_path / "cache"))
    out = tmp_path / "bench"
    assert main(["bench", "--suite", str(tiny), "--policies", "paper,shift-map,oracle", "--out", str(out),
                 "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "## Leaderboard: suite tiny v3" in text
    for name in ("results.json", "results.csv", "leaderboard.md", "gap_to_oracle.png", "traces_flat-0-25.png"):
        assert (out / name).is_file(), name
    data = json.loads((out / "results.json").read_text())
    gaps = {r["policy"]: r["gap_to_oracle_pct"] for r in data["summary"]}
    assert gaps["oracle"] == 0.0 and gaps["paper"] >= 0.0 and gaps["shift-map"] >= 0.0


def test_suites_load_and_bad_suites_are_clear(tmp_path):
    assert {"default", "hills", "soft-soil", "laden", "heldout"} <= set(available_suites())
    for name in available_suites():
        suite = load_suite(name)
        assert suite.scenarios and suite.version
    heldout = {s.name for s in load_suite("heldout").scenarios}
    for name in ("default", "hills", "soft-soil", "laden"):
        assert not heldout & {s.name for s in load_suite(name).scenarios}
    (tmp_path / "bad.toml").write_text('name = "b"\nversion = "1"\n[[scenario]]\nname = "x"\ngrade_pc = 3\n')
    with pytest.raises(ConfigError, match="grade_pc"):
        load_suite(tmp_path / "bad.toml")
    with pytest.raises(ConfigError, match="not found"):
        load_suite("nope")


def test_both_gap_figures_by_hand(tiny):
    from agents.benchmark import BenchmarkResult

    suite = load_suite(tiny)
    limit = {s.name: s.time_limit_s for s in suite.scenarios}["hill-0-12"]

    def rec(policy, scenario, t):
        return {"policy": policy, "scenario": scenario, "time_s": t, "reached": t is not None,
                "end_reason": "target" if t is not None else "stall", "shifts": 1, "fuel_kg": 0.1,
                "energy_residual": 0.0}

    # oracle 20 s and 4 s; "a" is 1 s slower on each; "b" fails the short climb
    records = [rec("oracle", "flat-0-25", 20.0), rec("oracle", "hill-0-12", 4.0),
               rec("a", "flat-0-25", 21.0), rec("a", "hill-0-12", 5.0),
               rec("b", "flat-0-25", 20.0), rec("b", "hill-0-12", None)]
    rows = {r["policy"]: r for r in BenchmarkResult(suite, "paper-14t", ["oracle", "a", "b"], records, {}).summary()}
    # gap of the mean time: (26/2) / (24/2) - 1 = 8.33 %; mean of the gaps: (5 % + 25 %) / 2 = 15 %
    assert rows["a"]["gap_to_oracle_pct"] == pytest.approx(100 * (13.0 / 12.0 - 1))
    assert rows["a"]["mean_scenario_gap_pct"] == pytest.approx(15.0)
    # a failure counts as the time limit in both figures, and is counted
    assert rows["b"]["mean_time_s"] == pytest.approx((20.0 + limit) / 2)
    assert rows["b"]["mean_scenario_gap_pct"] == pytest.approx(100 * (limit / 4.0 - 1) / 2)
    assert rows["b"]["failed"] == 1 and rows["oracle"]["mean_scenario_gap_pct"] == 0.0
