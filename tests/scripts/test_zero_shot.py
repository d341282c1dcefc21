"""scripts/zero_shot.py: its vehicle groups, and both gap figures with the oracle's unreachable scenarios apart."""

import numpy as np
import pytest
from extras import require
from script_module import load_script

from agents.baselines.paper import PaperPolicy
from tcenv.config.suites import load_suite


def test_groups_are_a_sets_members_or_a_preset():
    zs = load_script("zero_shot")
    inter = zs.group_vehicles("interpolation", "paper-14t")
    assert [v.name for v in inter] == [f"interpolation-{k:03d}" for k in range(8)]
    assert [v.name for v in zs.group_vehicles("fmtv", "paper-14t")] == ["fmtv"]
    # the test haulers run the hauler suite (the default suite's targets lie above their top speeds)
    haulers = zs.group_vehicles("haulers", "paper-14t")
    assert len(haulers) == 8 and min(v.vehicle.mass_kg for v in haulers) >= 5.0 * 14000
    assert zs.SUITES_BY_GROUP["haulers"] == ("hauler",) and "haulers" in zs.DEFAULT_GROUPS


def test_rows_count_failures_apart_from_what_the_oracle_cannot_reach(monkeypatch):
    zs = load_script("zero_shot")
    # per vehicle group: the default suite's 10 and the held-out suite's 6 scenarios on one vehicle (fmtv)
    oracle = {10: np.array([10.0] * 9 + [60.0]), 6: np.array([20.0] * 6)}
    policy = {10: np.array([11.0] * 8 + [60.0, 60.0]), 6: np.array([20.0] * 5 + [22.0])}
    monkeypatch.setattr(zs, "set_oracle_times", lambda es, cfg: oracle[len(es)])
    monkeypatch.setattr(zs, "policy_times", lambda pol, es, cfg: policy[len(es)])
    rows = zs.evaluate({"p": PaperPolicy()}, ["fmtv"], "paper-14t")
    default, heldout = rows
    assert (default["suite"], default["scenarios"], default["unreachable"], default["failed"]) == ("default", 10, 1, 1)
    # per-scenario gaps: eight of +10 %, one failure at the limit (+500 %), the unreachable one 0
    assert default["mean_scenario_gap_pct"] == pytest.approx((8 * 10.0 + 500.0) / 10)
    assert default["gap_mean_time_pct"] == pytest.approx(100 * (np.mean(policy[10]) / np.mean(oracle[10]) - 1))
    assert heldout["mean_scenario_gap_pct"] == pytest.approx(10.0 / 6) and heldout["failed"] == 0
    text = zs.table(rows)
    assert "| p | fmtv (1) | default | " in text and "| 1 of 10 |" in text
    # every scenario's time beside the oracle's, named by vehicle and scenario, for a comparison of two models
    per = default["per_scenario"]
    suite = load_suite("default").scenarios
    assert [p["scenario"] for p in per] == [f"fmtv/{sc.name}" for sc in suite]
    assert [p["limit_s"] for p in per] == [sc.time_limit_s for sc in suite]
    assert [p["time_s"] for p in per] == list(policy[10]) and [p["oracle_time_s"] for p in per] == list(oracle[10])


def test_a_saved_model_directory_runs_as_its_policy():
    require("stable_baselines3")  # this test only: the others need no training extra
    from agents.rl.ppo import SHIPPED_GENERAL, PPOPolicy

    zs = load_script("zero_shot")
    policy = zs.run_policy(SHIPPED_GENERAL)
    assert isinstance(policy, PPOPolicy) and policy.env_config == PPOPolicy(SHIPPED_GENERAL).env_config
