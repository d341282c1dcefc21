"""The benchmark: records, results.json schema, leaderboard and the CLI."""

import csv
import json
from pathlib import Path

import jsonschema
import pytest

from agents.benchmark import RESULTS_SCHEMA, run_benchmark
from agents.registry import make_policy
from tcenv.cli import main
from tcenv.config import ConfigError
from tcenv.config.suites import available_suites, load_suite
from tcenv.sim.run import accelerate

#: the stored copy of the results.json schema: a change to the module's schema has to be made here too, on purpose
SCHEMA_COPY = Path(__file__).resolve().parent / "data" / "results_schema.json"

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
    assert "| policy | mean time s | gap to oracle | gap to reference | gap to lower bound |" in md
    assert "flat-0-25" in md


def test_schema_rejects_a_broken_record():
    good = {"suite": "x", "suite_version": "1", "tcenv_version": "0", "preset": "p", "summary": [],
            "records": [{"policy": "a", "scenario": "b", "time_s": 1.0, "reached": True, "shifts": 0, "fuel_kg": 0}]}
    jsonschema.validate(good, RESULTS_SCHEMA)
    bad = json.loads(json.dumps(good))
    bad["records"][0]["time_s"] = -1
    with pytest.raises(jsonschema.ValidationError, match="-1"):
        jsonschema.validate(bad, RESULTS_SCHEMA)


def _doc(**record):
    base = {"policy": "a", "scenario": "b", "shifts": 0, "fuel_kg": 0.0}
    return {"suite": "x", "suite_version": "1", "tcenv_version": "0", "preset": "p", "summary": [],
            "records": [{**base, **record}]}


@pytest.mark.parametrize("record", [
    {"reached": True, "time_s": 3.5, "end_reason": "target"},
    {"reached": True, "time_s": 3.5},
    {"reached": False, "time_s": None, "end_reason": "stall"},
    {"reached": False, "time_s": None, "end_reason": "time_limit"},
])
def test_schema_accepts_consistent_reached_time_and_end(record):
    jsonschema.validate(_doc(**record), RESULTS_SCHEMA)


@pytest.mark.parametrize(("record", "why"), [
    ({"reached": True, "time_s": None, "end_reason": "target"}, "reached without a time"),
    ({"reached": False, "time_s": 3.5, "end_reason": "stall"}, "a time without reaching"),
    ({"reached": False, "time_s": 3.5, "end_reason": "time_limit"}, "a time without reaching"),
    ({"reached": True, "time_s": 3.5, "end_reason": "stall"}, "reached, but ended in a stall"),
    ({"reached": True, "time_s": 3.5, "end_reason": "time_limit"}, "reached, but ended at the time limit"),
    ({"reached": False, "time_s": None, "end_reason": "target"}, "ended at the target without reaching it"),
])
def test_schema_ties_reached_to_time_and_end_reason(record, why):
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(_doc(**record), RESULTS_SCHEMA)


def test_schema_equals_its_stored_copy():
    jsonschema.Draft202012Validator.check_schema(RESULTS_SCHEMA)
    assert json.loads(SCHEMA_COPY.read_text()) == RESULTS_SCHEMA, (
        f"RESULTS_SCHEMA changed: if on purpose, update {SCHEMA_COPY} (and the readers of results.json)")


def test_bench_cli_writes_everything(tiny, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TCENV_CACHE_DIR", str(tmp_path / "cache"))
    out = tmp_path / "bench"
    policies = ["paper", "shift-map", "oracle"]
    assert main(["bench", "--suite", str(tiny), "--policies", ",".join(policies), "--out", str(out),
                 "--trace-scenario", "hill-0-12", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "## Leaderboard: suite tiny v3" in text
    for name in ("results.json", "results.csv", "leaderboard.md", "gap_to_oracle.png", "traces_hill-0-12.png"):
        assert (out / name).is_file(), name
    assert not (out / "traces_flat-0-25.png").exists()  # the trace plot is of the scenario asked for
    assert (out / "leaderboard.md").read_text() in text
    data = json.loads((out / "results.json").read_text())
    jsonschema.validate(data, RESULTS_SCHEMA)
    suite = load_suite(tiny)
    names = [sc.name for sc in suite.scenarios]
    records = {(r["policy"], r["scenario"]): r for r in data["records"]}
    assert len(records) == len(data["records"]) == len(policies) * len(names)
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [(r["policy"], r["scenario"]) for r in rows] == [(r["policy"], r["scenario"]) for r in data["records"]]
    assert [float(r["time_s"]) for r in rows] == [r["time_s"] for r in data["records"]]

    # each record is that of a separate run of its policy on its scenario alone; the oracle searches afresh,
    # with an empty cache, so that none of the benchmark's results is reused
    monkeypatch.setenv("TCENV_CACHE_DIR", str(tmp_path / "cache_direct"))
    limits = {sc.name: sc.time_limit_s for sc in suite.scenarios}
    t = {}
    for p in policies:
        for sc in suite.scenarios:
            res = accelerate(make_policy(p), sc, preset=suite.preset)
            r = records[p, sc.name]
            assert r["reached"] == bool(res.reached[0]) and r["end_reason"] == res.end_reason[0], (p, sc.name)
            assert r["time_s"] == (float(res.target_time[0]) if res.reached[0] else None), (p, sc.name)  # bitwise
            t[p, sc.name] = r["time_s"] if r["reached"] else limits[sc.name]

    # both gap figures by hand from the records, in the summary and in the printed leaderboard
    summary = {r["policy"]: r for r in data["summary"]}
    oracle_mean = sum(t["oracle", s] for s in names) / len(names)
    for p in ("paper", "shift-map"):
        mean = sum(t[p, s] for s in names) / len(names)
        gap = 100.0 * (mean / oracle_mean - 1.0)
        per = 100.0 * sum(t[p, s] / t["oracle", s] - 1.0 for s in names) / len(names)
        assert summary[p]["mean_time_s"] == pytest.approx(mean, rel=1e-12)
        assert summary[p]["gap_to_oracle_pct"] == pytest.approx(gap, rel=1e-9)
        assert summary[p]["mean_scenario_gap_pct"] == pytest.approx(per, rel=1e-9)
        assert f"| {p} | {mean:.2f} | {gap:+.2f} % / {per:+.2f} % |" in text
    # the two figures differ here (the short climb weighs more in the mean of the gaps), so neither stands in
    # for the other unnoticed
    assert summary["paper"]["gap_to_oracle_pct"] != pytest.approx(summary["paper"]["mean_scenario_gap_pct"], abs=0.1)


def test_bench_fuel_and_shifts_are_those_of_each_scenarios_own_run(tiny):
    suite = load_suite(tiny)
    res = run_benchmark(suite, ["paper"])
    for sc in suite.scenarios:
        alone = accelerate(make_policy("paper"), sc, preset=suite.preset)
        r = next(r for r in res.records if r["scenario"] == sc.name)
        assert r["time_s"] == float(alone.target_time[0])  # the time is latched at the target: the same
        assert (r["shifts"], r["fuel_kg"]) == (int(alone.shifts[0]), float(alone.fuel_kg[0])), sc.name
        assert r["energy_residual"] == float(alone.energy["residual_relative"][0]), sc.name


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


def test_summary_reads_gaps_against_the_reference_and_the_bound_and_shows_who_beats_the_reference(tiny):
    from agents.benchmark import BenchmarkResult

    suite = load_suite(tiny)

    def rec(policy, scenario, t):
        return {"policy": policy, "scenario": scenario, "time_s": t, "reached": True, "end_reason": "target",
                "shifts": 1, "fuel_kg": 0.1, "energy_residual": 0.0}

    # reference 20 s and 4 s, bound 10 s and 2 s; "a" 1 s slower on each; "fast" beats the reference on the climb
    records = [rec("reference", "flat-0-25", 20.0), rec("reference", "hill-0-12", 4.0),
               rec("a", "flat-0-25", 21.0), rec("a", "hill-0-12", 5.0),
               rec("fast", "flat-0-25", 20.0), rec("fast", "hill-0-12", 3.9)]
    bounds = {"flat-0-25": 10.0, "hill-0-12": 2.0}
    result = BenchmarkResult(suite, "paper-14t", ["reference", "a", "fast"], records, {}, lower_bounds=bounds)
    rows = {r["policy"]: r for r in result.summary()}
    assert rows["a"]["gap_to_reference_pct"] == pytest.approx(100 * (26.0 / 24.0 - 1))
    assert rows["a"]["mean_scenario_gap_to_reference_pct"] == pytest.approx(15.0)
    assert rows["a"]["gap_to_bound_pct"] == pytest.approx(100 * (26.0 / 12.0 - 1))
    assert rows["a"]["mean_scenario_gap_to_bound_pct"] == pytest.approx(100 * (1.1 + 1.5) / 2)
    assert rows["a"]["gap_to_oracle_pct"] is None  # no oracle ran: the old fields keep their meaning
    assert [rows[p]["beats_reference"] for p in ("reference", "a", "fast")] == [0, 0, 1]
    assert result.bracket() == [{"scenario": "flat-0-25", "lower_bound_s": 10.0, "reference_s": 20.0},
                                {"scenario": "hill-0-12", "lower_bound_s": 2.0, "reference_s": 4.0}]
    board = result.leaderboard()
    assert "| fast | 11.95 |" in board and "| 1 |" in board  # the policy that beats the reference is shown
    assert "| hill-0-12 | 2.00 | 4.00 | 5.00 | 3.90 |" in board
    doc = result.to_json()
    jsonschema.validate(doc, RESULTS_SCHEMA)
    # a scenario no run can reach has no bound: null in the bracket, and no gap to the bound
    unreachable = BenchmarkResult(suite, "paper-14t", ["reference", "a"], records[:4], {},
                                  lower_bounds={"flat-0-25": 10.0, "hill-0-12": float("inf")})
    assert unreachable.bracket()[1]["lower_bound_s"] is None
    assert {r["policy"]: r for r in unreachable.summary()}["a"]["gap_to_bound_pct"] is None
    jsonschema.validate(unreachable.to_json(), RESULTS_SCHEMA)


def test_bench_cli_with_the_reference_draws_the_bracket(tiny, tmp_path, monkeypatch, capsys):
    import agents.search.reference

    monkeypatch.setenv("TCENV_CACHE_DIR", str(tmp_path / "cache"))
    # the reference seeded by the paper's schedule alone, so that the test needs no oracle search
    monkeypatch.setattr(agents.search.reference, "seed_names", lambda: ["paper"])
    out = tmp_path / "bench"
    assert main(["bench", "--suite", str(tiny), "--policies", "paper,reference", "--out", str(out),
                 "--no-progress"]) == 0
    assert (out / "bracket.png").is_file()
    data = json.loads((out / "results.json").read_text())
    jsonschema.validate(data, RESULTS_SCHEMA)
    times = {(r["policy"], r["scenario"]): r["time_s"] for r in data["records"]}
    for b in data["bracket"]:
        ref = b["reference_s"]
        assert b["lower_bound_s"] < ref == times["reference", b["scenario"]] <= times["paper", b["scenario"]]
    summary = {r["policy"]: r for r in data["summary"]}
    assert summary["paper"]["beats_reference"] == 0 and summary["paper"]["gap_to_reference_pct"] >= 0.0
    assert "gap to lower bound" in capsys.readouterr().out
