"""Scaling of ``tcenv bench --ray``: 1 vs 2 Ray workers on this machine, the per-task overhead, chunk sizes.

    python scripts/bench_ray_scaling.py [--scenarios 48] [--policies paper,tractive-envelope,envelope-search]

Runs one benchmark (randomised scenarios of v1's training distribution, under the protections) three
ways in one process: locally without Ray, and on a local Ray instance with 1 and with 2 workers (numba
and torch pinned to one thread per worker). Then it times empty Ray tasks (the scheduling overhead per
task) and the 2-worker run at several chunk sizes. It checks that every run gives the same records and
prints the throughput in scenario runs per second and the ratios against the 1-worker run, plus a
K-node estimate from these figures (docs/cluster.md).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from typing import TypeVar

import numba
import ray

from agents.benchmark import run_benchmark
from agents.cluster import DEFAULT_CHUNK
from agents.cluster.bench import RayDistributor
from agents.rl.validation import validation_scenarios
from tcenv.config.suites import Suite
from tcenv.envs.config import env_config

T = TypeVar("T")

#: empty Ray tasks timed for the scheduling overhead per task
EMPTY_TASKS = 1000


def _timed(fn: Callable[[], T]) -> tuple[T, float]:
    """``fn()`` and its wall time, s."""
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def main() -> None:
    """Measure and print (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenarios", type=int, default=48)
    ap.add_argument("--policies", default="paper,tractive-envelope,envelope-search")
    ap.add_argument("--chunks", default="1,4,12", help="chunk sizes tried with 2 workers")
    args = ap.parse_args()
    cfg = env_config({}, 1)
    suite = Suite("scaling", "-", "randomised v1 scenarios", cfg.preset,
                  tuple(validation_scenarios(cfg, seed=7, size=args.scenarios)))
    policies = args.policies.split(",")
    runs = args.scenarios * len(policies)
    # warm every numba kernel in this process first, so that no measurement pays a compile
    run_benchmark(Suite("warm", "-", "", cfg.preset, suite.scenarios[:2]), policies, protections=True)
    numba.set_num_threads(1)
    local, t_local = _timed(lambda: run_benchmark(suite, policies, protections=True))
    rows = [{"how": "local, one process, 1 numba thread", "workers": 0, "chunk": "-", "wall_s": t_local}]
    per_worker: dict[int, float] = {}
    for workers in (1, 2):
        ray.init(num_cpus=workers, log_to_driver=False)
        # one task per worker first: the workers start and compile (numba's cache) before the timing
        run_benchmark(Suite("warm", "-", "", cfg.preset, suite.scenarios[:workers]), policies, protections=True,
                      distributor=RayDistributor(chunk_size=1))
        res, t = _timed(lambda: run_benchmark(suite, policies, protections=True,
                                              distributor=RayDistributor(chunk_size=DEFAULT_CHUNK)))
        assert res.records == local.records, "a Ray run differs from the local one"
        rows.append({"how": "ray", "workers": workers, "chunk": DEFAULT_CHUNK, "wall_s": t})
        per_worker[workers] = t
        if workers == 2:
            for size in (int(c) for c in args.chunks.split(",")):
                if size == DEFAULT_CHUNK:
                    continue
                res, t = _timed(lambda size=size: run_benchmark(suite, policies, protections=True,
                                                                distributor=RayDistributor(chunk_size=size)))
                assert res.records == local.records
                rows.append({"how": "ray", "workers": 2, "chunk": size, "wall_s": t})

            @ray.remote(num_cpus=1)
            def nothing() -> None:
                return None

            ray.get([nothing.remote() for _ in range(50)])
            _, t_empty = _timed(lambda: ray.get([nothing.remote() for _ in range(EMPTY_TASKS)]))
        ray.shutdown()
    print(f"{args.scenarios} scenarios x {len(policies)} policies ({', '.join(policies)}) = {runs} scenario runs; "
          "the same records in every run")
    print("| how | workers | chunk | wall s | scenario runs/s | vs 1 worker |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['how']} | {r['workers']} | {r['chunk']} | {r['wall_s']:.1f} | {runs / r['wall_s']:.2f} | "
              f"{per_worker[1] / r['wall_s']:.2f}x |")
    overhead_ms = 1000.0 * t_empty / EMPTY_TASKS
    print(f"empty task, 2 workers: {overhead_ms:.2f} ms per task ({EMPTY_TASKS} tasks)")
    per_scenario_s = per_worker[1] / runs
    print(json.dumps({"seconds_per_scenario_run_one_worker": per_scenario_s, "task_overhead_ms": overhead_ms,
                      "speedup_2_workers": per_worker[1] / per_worker[2]}))


if __name__ == "__main__":
    main()
