"""``tcenv bench --ray``: the same records as the local run, the oracle cache filled, dead workers retried.

Runs on a local Ray instance of 2 workers (the ray extra; CI's interop stage installs it).
"""

import json
import os
from pathlib import Path

import pytest
from extras import require

ray = require("ray")

from agents.benchmark import run_benchmark  # noqa: E402
from agents.cluster.bench import RayDistributor, chunks  # noqa: E402
from agents.registry import make_policy  # noqa: E402
from tcenv.config.scenario import Scenario  # noqa: E402
from tcenv.config.suites import Suite  # noqa: E402

HERE = Path(__file__).resolve().parent
POLICIES = ["paper", "rpm-threshold", "shift-map", "tractive-optimal", "tractive-envelope", "envelope-search",
            "random", "oracle", "ppo"]


@pytest.fixture(scope="module")
def suite():
    """Three short scenarios: a flat run, a climb and soft soil."""
    return Suite("ray-tiny", "1", "the Ray tests' suite", "paper-14t", (
        Scenario(name="flat-0-25", target_speed_kmh=25.0),
        Scenario(name="hill-0-12", grade_pct=15.0, target_speed_kmh=12.0),
        Scenario(name="soft-0-15", soil="soft", target_speed_kmh=15.0)))


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A local Ray instance of 2 workers; their oracle cache is not the driver's, as on a cluster."""
    worker_cache = tmp_path_factory.mktemp("worker-cache")
    marker = tmp_path_factory.mktemp("marker") / "died"
    ray.init(num_cpus=2, log_to_driver=False, runtime_env={"env_vars": {
        "TCENV_CACHE_DIR": str(worker_cache), "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get(
            "PYTHONPATH", "")]), "TCENV_TEST_DIE_ONCE": str(marker)}})
    yield {"worker_cache": worker_cache, "marker": marker}
    ray.shutdown()


def test_ray_bench_equals_the_local_run_and_fills_the_oracle_cache(suite, cluster, tmp_path, monkeypatch):
    local_cache, driver_cache = tmp_path / "local", tmp_path / "driver"
    monkeypatch.setenv("TCENV_CACHE_DIR", str(local_cache))
    local = run_benchmark(suite, POLICIES)
    monkeypatch.setenv("TCENV_CACHE_DIR", str(driver_cache))
    distributed = run_benchmark(suite, POLICIES, distributor=RayDistributor(chunk_size=1))
    assert distributed.skipped == local.skipped == []
    # bit for bit: every record, so the same leaderboard
    assert json.dumps(distributed.records) == json.dumps(local.records)
    assert distributed.leaderboard() == local.leaderboard()
    # the workers searched (their own cache got the results) and the driver's cache was filled from them
    worker_files = sorted(p.name for p in (cluster["worker_cache"] / "oracle").glob("*.json"))
    driver_files = sorted(p.name for p in (driver_cache / "oracle").glob("*.json"))
    assert len(driver_files) == len(suite.scenarios) and driver_files == worker_files
    assert driver_files == sorted(p.name for p in (local_cache / "oracle").glob("*.json"))
    for name in driver_files:
        assert (driver_cache / "oracle" / name).read_text() == (local_cache / "oracle" / name).read_text()


def test_a_dead_worker_is_retried_and_nothing_is_lost(suite, cluster):
    marker: Path = cluster["marker"]
    assert not marker.exists()
    spec = "dying_policy:DyingOncePolicy"
    res = run_benchmark(suite, ["paper", spec], distributor=RayDistributor(chunk_size=1))
    assert marker.exists()  # a worker did die (its pid is in the file) ...
    assert int(marker.read_text()) > 0 and res.skipped == []
    # ... and its task ran again: the same records as the paper's schedule, which it is
    mine = [{**r, "policy": "paper"} for r in res.records if r["policy"] == spec]
    assert mine == [r for r in res.records if r["policy"] == "paper"]


def test_a_failing_policy_is_skipped_and_the_others_kept(suite, cluster):
    res = run_benchmark(suite, ["paper", "dying_policy:RaisingPolicy"], distributor=RayDistributor())
    assert res.policies == ["paper"] and len(res.records) == len(suite.scenarios)
    assert res.skipped == [{"policy": "dying_policy:RaisingPolicy",
                            "reason": "error during its run: RuntimeError: a policy that fails"}]


def test_batch_dependent_policies_run_whole():
    assert chunks(make_policy("random"), 10, 3) == [range(10)]
    assert chunks(make_policy("paper"), 10, 4) == [range(0, 4), range(4, 8), range(8, 10)]
