"""Run policies on a scenario suite and rank them (the benchmark behind ``tcenv bench``)."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from agents.base import Policy
from agents.gaps import gap_of_mean_time_pct, mean_scenario_gap_pct
from agents.registry import MissingExtraError, make_policy
from tcenv import __version__
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.presets import load_preset
from tcenv.config.scenario import Scenario
from tcenv.config.suites import Suite
from tcenv.sim.lower_bound import lower_bound_s
from tcenv.sim.params import Protections
from tcenv.sim.run import RunResult, accelerate

#: a policy "beats" the reference on a scenario where it is faster by more than this fraction (a batch-dependent
#: policy, PPO or random, may act differently in another batch than in the reference's seed run)
BEATS_REFERENCE_SLACK = 1e-4

RECORD_FIELDS = ("policy", "scenario", "time_s", "reached", "end_reason", "shifts", "fuel_kg", "energy_residual")

#: JSON schema of results.json (draft 2020-12); tests validate against it
RESULTS_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["suite", "suite_version", "tcenv_version", "preset", "summary", "records"],
    "properties": {
        "suite": {"type": "string"},
        "suite_version": {"type": "string"},
        "tcenv_version": {"type": "string"},
        "preset": {"type": "string"},
        "protections": {"type": "boolean"},
        "integrator": {"enum": ["fixed", "adaptive"]},
        # per scenario: the certified lower bound on its time (null: no run can reach the target) and the
        # reference's time (null where the reference did not run or reached nothing)
        "bracket": {
            "type": "array",
            "items": {"type": "object", "required": ["scenario", "lower_bound_s", "reference_s"],
                      "properties": {"scenario": {"type": "string"},
                                     "lower_bound_s": {"type": ["number", "null"], "minimum": 0},
                                     "reference_s": {"type": ["number", "null"], "minimum": 0}}},
        },
        # policies that did not run, and why (incompatible with the preset or the rules, an extra missing,
        # an error during their run); every other policy's records are complete
        "skipped": {
            "type": "array",
            "items": {"type": "object", "required": ["policy", "reason"],
                      "properties": {"policy": {"type": "string"}, "reason": {"type": "string"}}},
        },
        "summary": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["policy", "mean_time_s", "reached", "failed", "gap_to_oracle_pct",
                             "mean_scenario_gap_pct"],
                "properties": {
                    "policy": {"type": "string"},
                    "mean_time_s": {"type": "number", "minimum": 0},
                    "reached": {"type": "integer", "minimum": 0},
                    "failed": {"type": "integer", "minimum": 0},
                    "mean_shifts": {"type": "number", "minimum": 0},
                    "mean_fuel_kg": {"type": "number", "minimum": 0},
                    "gap_to_oracle_pct": {"type": ["number", "null"]},
                    "mean_scenario_gap_pct": {"type": ["number", "null"]},
                    # the same two figures against the reference and against the lower bound (null where
                    # the reference did not run, or a scenario has no finite bound)
                    "gap_to_reference_pct": {"type": ["number", "null"]},
                    "mean_scenario_gap_to_reference_pct": {"type": ["number", "null"]},
                    "gap_to_bound_pct": {"type": ["number", "null"]},
                    "mean_scenario_gap_to_bound_pct": {"type": ["number", "null"]},
                    # scenarios on which this policy is faster than the reference (by more than 0.01 %)
                    "beats_reference": {"type": "integer", "minimum": 0},
                },
            },
        },
        "records": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["policy", "scenario", "time_s", "reached", "shifts", "fuel_kg"],
                "properties": {
                    "policy": {"type": "string"},
                    "scenario": {"type": "string"},
                    "time_s": {"type": ["number", "null"], "minimum": 0},
                    "reached": {"type": "boolean"},
                    "end_reason": {"enum": ["target", "stall", "time_limit"]},
                    "shifts": {"type": "integer", "minimum": 0},
                    "fuel_kg": {"type": "number", "minimum": 0},
                    "energy_residual": {"type": "number"},
                },
                # a reached target has a time and ends at the target; a failure has no time and another end
                "if": {"properties": {"reached": {"const": True}}, "required": ["reached"]},
                "then": {"properties": {"time_s": {"type": "number"}, "end_reason": {"const": "target"}}},
                "else": {"properties": {"time_s": {"type": "null"}, "end_reason": {"enum": ["stall", "time_limit"]}}},
            },
        },
    },
}


@dataclasses.dataclass
class BenchmarkResult:
    """Outcome of ``run_benchmark``.

    Attributes:
        suite: the suite that was run.
        preset: the preset the vehicles were built from.
        policies: the policy specs, in the order given.
        records: one record per policy and scenario, with the ``RECORD_FIELDS``.
        runs: the ``RunResult`` of each policy spec run here (not of those resumed from a store).
        protections: whether the policies ran under the simulator's TCU protections.
        skipped: ``{"policy", "reason"}`` of each policy that did not run.
        integrator: the simulator's integrator (``"fixed"``: v0's and v1's; ``"adaptive"``: v2's).
        lower_bounds: per scenario name, the certified lower bound on its time (s; inf: unreachable).
    """

    suite: Suite
    preset: str
    policies: list[str]
    records: list[dict[str, Any]]
    runs: dict[str, RunResult]
    protections: Protections = False
    skipped: list[dict[str, str]] = dataclasses.field(default_factory=list)
    integrator: str = "fixed"
    lower_bounds: dict[str, float] = dataclasses.field(default_factory=dict)

    def time(self, policy: str, scenario: str) -> float | None:
        for r in self.records:
            if r["policy"] == policy and r["scenario"] == scenario:
                return r["time_s"]  # type: ignore[no-any-return]
        raise KeyError((policy, scenario))

    def summary(self) -> list[dict[str, Any]]:
        """Per policy: mean time and the gaps to the oracle, the reference and the lower bound, two figures each.

        A failure counts as the scenario's time limit. ``gap_to_oracle_pct`` is the gap of the mean time
        (long scenarios weigh most); ``mean_scenario_gap_pct`` the mean of the per-scenario gaps, in
        which every scenario counts equally (short climbs hide inside the mean time). The same pair
        against the reference (``*_to_reference_pct``, where it ran) and against the lower bound
        (``*_to_bound_pct``); ``beats_reference`` counts the scenarios where the policy is faster than
        the reference, which the leaderboard shows rather than hides.
        """
        limits = {s.name: s.time_limit_s for s in self.suite.scenarios}

        def times(policy: str) -> dict[str, float]:
            return {r["scenario"]: r["time_s"] if r["reached"] else limits[r["scenario"]]
                    for r in self.records if r["policy"] == policy}

        oracle = times("oracle") if "oracle" in self.policies else None
        reference = times("reference") if "reference" in self.policies else None
        bound = self.lower_bounds if self.lower_bounds and all(
            math.isfinite(self.lower_bounds.get(s.name, math.inf)) for s in self.suite.scenarios) else None
        rows = []
        for p in self.policies:
            rec = [r for r in self.records if r["policy"] == p]
            t = times(p)
            mine = list(t.values())

            g_o, g_os = _gaps(t, oracle)
            g_r, g_rs = _gaps(t, reference)
            g_b, g_bs = _gaps(t, bound)
            beats = sum(1 for r in rec if reference is not None and r["reached"]
                        and r["time_s"] < reference[r["scenario"]] * (1.0 - BEATS_REFERENCE_SLACK))
            rows.append({
                "policy": p, "mean_time_s": float(np.mean(mine)),
                "reached": sum(r["reached"] for r in rec), "failed": sum(not r["reached"] for r in rec),
                "mean_shifts": float(np.mean([r["shifts"] for r in rec])),
                "mean_fuel_kg": float(np.mean([r["fuel_kg"] for r in rec])),
                "gap_to_oracle_pct": g_o, "mean_scenario_gap_pct": g_os,
                "gap_to_reference_pct": g_r, "mean_scenario_gap_to_reference_pct": g_rs,
                "gap_to_bound_pct": g_b, "mean_scenario_gap_to_bound_pct": g_bs,
                "beats_reference": beats,
            })
        return rows

    def bracket(self) -> list[dict[str, Any]]:
        """Per scenario: the lower bound and the reference's time (s; None where there is none)."""
        out = []
        for sc in self.suite.scenarios:
            lb = self.lower_bounds.get(sc.name, math.inf)
            ref = next((r["time_s"] for r in self.records if r["policy"] == "reference" and r["scenario"] == sc.name),
                       None)
            out.append({"scenario": sc.name, "lower_bound_s": lb if math.isfinite(lb) else None, "reference_s": ref})
        return out

    def to_json(self) -> dict[str, Any]:
        return {"suite": self.suite.name, "suite_version": self.suite.version, "tcenv_version": __version__,
                "preset": self.preset, "protections": self.protections, "integrator": self.integrator,
                "skipped": self.skipped, "bracket": self.bracket(),
                "summary": self.summary(), "records": self.records}

    def write(self, out: Path) -> list[Path]:
        out.mkdir(parents=True, exist_ok=True)
        (out / "results.json").write_text(json.dumps(self.to_json(), indent=2))
        with (out / "results.csv").open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(RECORD_FIELDS))
            w.writeheader()
            for r in self.records:
                w.writerow({k: r[k] for k in RECORD_FIELDS})
        (out / "leaderboard.md").write_text(self.leaderboard())
        return [out / "results.json", out / "results.csv", out / "leaderboard.md"]

    def leaderboard(self) -> str:
        names = [s.name for s in self.suite.scenarios]
        rules = (", TCU protections on" if self.protections else "") + (
            " (the upshift at the governor let through)" if self.protections == "governor" else "") + (
            f", {self.integrator} integrator" if self.integrator != "fixed" else "")
        lines = [f"## Leaderboard: suite {self.suite.name} v{self.suite.version}, preset {self.preset}{rules}", "",
                 "Gaps as the gap of the mean time / the mean of the per-scenario gaps; a failure counts as the "
                 "scenario's time limit.", "",
                 "| policy | mean time s | gap to oracle | gap to reference | gap to lower bound | faster than "
                 "reference | reached | failed | shifts | fuel kg |",
                 "|---|---|---|---|---|---|---|---|---|---|"]

        def pair(r: dict[str, Any], mean: str, per: str) -> str:
            if r[mean] is None:
                return "n/a"
            return f"{r[mean]:+.2f} % / {r[per]:+.2f} %"

        for r in sorted(self.summary(), key=lambda r: r["mean_time_s"]):
            beats = "n/a" if "reference" not in self.policies else str(r["beats_reference"])
            lines.append(f"| {r['policy']} | {r['mean_time_s']:.2f} | "
                         f"{pair(r, 'gap_to_oracle_pct', 'mean_scenario_gap_pct')} | "
                         f"{pair(r, 'gap_to_reference_pct', 'mean_scenario_gap_to_reference_pct')} | "
                         f"{pair(r, 'gap_to_bound_pct', 'mean_scenario_gap_to_bound_pct')} | {beats} | "
                         f"{r['reached']} | {r['failed']} | {r['mean_shifts']:.1f} | {r['mean_fuel_kg']:.3f} |")
        if self.skipped:
            lines += ["", "Skipped (did not run):", ""] + [f"- {s['policy']}: {s['reason']}" for s in self.skipped]
        lines += ["", "Time to target speed per scenario, s (failures: the end reason); lower bound: no command "
                  "sequence is faster (n/a: none reaches the target).", "",
                  "| scenario | lower bound | " + " | ".join(self.policies) + " |",
                  "|---" * (len(self.policies) + 2) + "|"]
        bracket = {b["scenario"]: b for b in self.bracket()}
        for sc in names:
            lb = bracket[sc]["lower_bound_s"]
            cells = ["n/a" if lb is None else f"{lb:.2f}"]
            for p in self.policies:
                r = next(x for x in self.records if x["policy"] == p and x["scenario"] == sc)
                cells.append(f"{r['time_s']:.2f}" if r["reached"] else r["end_reason"])
            lines.append(f"| {sc} | " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"


def _gaps(times: dict[str, float], ref: dict[str, float] | None) -> tuple[float | None, float | None]:
    """The gap of the mean time and the mean per-scenario gap of ``times`` to ``ref`` (by scenario), in %."""
    if ref is None:
        return None, None
    mine = list(times.values())
    theirs = [ref[s] for s in times]
    return gap_of_mean_time_pct(mine, theirs), mean_scenario_gap_pct(mine, theirs)


def policy_records(spec: str, scenarios: Sequence[Scenario], res: RunResult) -> list[dict[str, Any]]:
    """The benchmark's records of one policy's run of ``scenarios`` (one per scenario, in their order)."""
    return [{
        "policy": spec, "scenario": sc.name, "time_s": float(res.target_time[k])
        if math.isfinite(res.target_time[k]) else None,
        "reached": bool(math.isfinite(res.target_time[k])), "end_reason": res.end_reason[k],
        "shifts": int(res.shifts[k]), "fuel_kg": float(res.fuel_kg[k]),
        "energy_residual": float(res.energy["residual_relative"][k]),
    } for k, sc in enumerate(scenarios)]


#: what a distributor yields per policy: its records in scenario order, or the exception its run raised
Outcome = list[dict[str, Any]] | BaseException


class Distributor(Protocol):
    """Runs policies' suites elsewhere (``agents.cluster.bench.RayDistributor``); results as they finish."""

    def run(self, jobs: Sequence[tuple[str, Policy]], scenarios: Sequence[Scenario], config: DrivelineConfig,
            substep_s: float, protections: Protections, integrator: str = "fixed") -> Iterator[tuple[str, Outcome]]:
        """Yield ``(spec, records or exception)`` for every job, in the order they finish."""
        ...


def run_benchmark(suite: Suite, policies: Sequence[str], preset: str | None = None, substep_s: float = 0.005,
                  progress: Callable[[str], None] | None = None, protections: Protections = False,
                  store: RecordStore | None = None, distributor: Distributor | None = None,
                  integrator: str = "fixed") -> BenchmarkResult:
    """Every policy on every scenario of ``suite`` (all scenarios of a policy in one batched run).

    ``progress(name)`` is called after each policy. ``protections``: every policy runs under the
    simulator's TCU protections (the rules of ``tcenv/Acceleration-v1`` and ``-v2``), or none under them.
    ``integrator``: the simulator's (``"fixed"``, v0's and v1's; ``"adaptive"``, v2's).
    A bad spec raises before anything runs. A policy that cannot drive the preset under these rules
    (``Policy.incompatibility``), needs a missing extra, or raises during its run is reported in
    ``skipped`` with the reason, and the others go on. ``store``: finished records are written to it
    as they finish, and records already there under an equal ``run_key`` are reused. ``distributor``:
    the policies run there (on a Ray cluster, say) instead of here; the records are the same, and
    ``runs`` (the traces) stays empty for them.
    """
    preset_name = preset or suite.preset
    config = load_preset(preset_name)
    scenarios = list(suite.scenarios)
    runs: dict[str, RunResult] = {}
    skipped: list[dict[str, str]] = []
    made: dict[str, Policy] = {}
    for spec in policies:  # every spec resolved and checked before any simulation runs
        try:
            policy = make_policy(spec)
        except MissingExtraError as exc:
            skipped.append({"policy": spec, "reason": str(exc)})
            continue
        reason = policy.incompatibility(config, protections)
        if reason is not None:
            skipped.append({"policy": spec, "reason": reason})
        else:
            made[spec] = policy
    done: dict[str, list[dict[str, Any]]] = {}
    keys = {spec: run_key(suite, preset_name, protections, spec, policy, integrator) for spec, policy in made.items()}

    def finish(spec: str, outcome: Outcome) -> None:
        if isinstance(outcome, BaseException):  # one policy's failure must not throw away the others' results
            skipped.append({"policy": spec,
                            "reason": f"error during its run: {type(outcome).__name__}: {outcome}"})
        else:
            done[spec] = outcome
            if store is not None:
                store.add(keys[spec], outcome)
        if progress:
            progress(spec)

    todo: list[tuple[str, Policy]] = []
    for spec, policy in made.items():
        stored = store.get(keys[spec]) if store is not None else None
        if stored is not None:
            done[spec] = stored
            if progress:
                progress(spec)
        else:
            todo.append((spec, policy))
    if distributor is not None:
        for spec, outcome in distributor.run(todo, scenarios, config, substep_s, protections, integrator):
            finish(spec, outcome)
    else:
        for spec, policy in todo:
            try:
                res = accelerate(policy, scenarios, preset=config, substep_s=substep_s, protections=protections,
                                 integrator=integrator)
            except Exception as exc:
                finish(spec, exc)
                continue
            runs[spec] = res
            finish(spec, policy_records(spec, scenarios, res))
    # records in the order of the policies, however the runs finished
    ran = [p for p in policies if p in done]
    records = [r for p in ran for r in done[p]]
    bounds = {sc.name: lower_bound_s(config, sc) for sc in scenarios}
    return BenchmarkResult(suite, preset_name, ran, records, runs, protections, skipped, integrator, bounds)


def run_key(suite: Suite, preset: str, protections: Protections, spec: str, policy: Policy,
            integrator: str = "fixed") -> dict[str, Any]:
    """What a policy's records depend on: ``--resume`` reuses records only under an equal key."""
    return {"tcenv_version": __version__, "suite": suite.name, "suite_version": suite.version, "preset": preset,
            "protections": protections, "integrator": integrator, "policy": spec,
            "fingerprint": policy.fingerprint()}


class RecordStore:
    """Each finished policy's records, appended as one JSON line the moment the policy finishes.

    An interrupted benchmark (Ctrl-C, a crash) leaves every finished policy on disk; ``resume=True``
    reads them back, and ``run_benchmark`` skips a policy whose ``run_key`` is stored. Without
    ``resume`` the file starts afresh with the first record written.
    """

    def __init__(self, path: Path, resume: bool = False) -> None:
        self.path = path
        self.done: dict[str, list[dict[str, Any]]] = {}
        # without resume, the file is started afresh at the first record (not before: a run that fails
        # on a bad spec leaves an earlier run's records alone)
        self._append = resume
        if resume and path.is_file():
            for line in path.read_text().splitlines():
                if line.strip():
                    entry = json.loads(line)
                    self.done[self._id(entry["key"])] = entry["records"]

    @staticmethod
    def _id(key: dict[str, Any]) -> str:
        return json.dumps(key, sort_keys=True)

    def get(self, key: dict[str, Any]) -> list[dict[str, Any]] | None:
        return self.done.get(self._id(key))

    def add(self, key: dict[str, Any], records: list[dict[str, Any]]) -> None:
        self.done[self._id(key)] = records
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a" if self._append else "w") as fh:
            fh.write(json.dumps({"key": key, "records": records}) + "\n")
        self._append = True
