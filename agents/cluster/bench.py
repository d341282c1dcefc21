"""``tcenv bench --ray``: the benchmark's work as Ray tasks, with the results of the local run.

Each task runs one policy on a chunk of the suite's scenarios in one batched simulator run, on one core
(numba and torch pinned to one thread). A policy whose commands depend on its batch
(``Policy.batch_invariant`` False: ``random``'s one generator, ``ppo``'s batched inference) runs the
whole suite in one task, so its results do not change either. Chunks of batch-invariant policies
(the oracle's per-scenario searches among them) spread over the cluster.

Ray retries a task whose worker died (``max_retries``); the other tasks' results are kept, and each
policy's records go to the benchmark's record store as soon as all its chunks are in. Files a task
computed for tcenv's cache (the oracle's searches) come back with its records and are written on the
machine that runs ``tcenv bench``.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import ray

from agents.base import Policy
from agents.benchmark import Outcome, policy_records
from agents.cluster import DEFAULT_CHUNK
from agents.registry import make_policy
from agents.search.oracle import cache_dir, write_cache_file
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.scenario import Scenario
from tcenv.sim.params import Protections
from tcenv.sim.run import accelerate

#: retries of a task whose worker process died (Ray's default is 3)
MAX_RETRIES = 3


def pin_threads() -> None:
    """One numba and one torch thread in this process: a Ray worker is one core's worth of work."""
    import numba

    numba.set_num_threads(1)
    try:
        import torch
    except ImportError:
        return
    torch.set_num_threads(1)


def run_chunk(spec: str, scenarios: Sequence[Scenario], config: DrivelineConfig, substep_s: float,
              protections: Protections, integrator: str = "fixed") -> tuple[list[dict[str, Any]], dict[str, str]]:
    """One policy on some scenarios: (its records, the cache files it computed). The body of a Ray task."""
    pin_threads()
    policy = make_policy(spec)
    res = accelerate(policy, list(scenarios), preset=config, substep_s=substep_s, protections=protections,
                     integrator=integrator)
    return policy_records(spec, scenarios, res), policy.cache_files()


def chunks(policy: Policy, n: int, size: int) -> list[range]:
    """Index ranges of the scenario chunks of one policy: all ``n`` together unless it is batch-invariant."""
    if not policy.batch_invariant:
        return [range(n)]
    return [range(i, min(i + size, n)) for i in range(0, n, size)]


class RayDistributor:
    """A ``agents.benchmark.Distributor`` on Ray: ``run_benchmark(..., distributor=RayDistributor(address))``.

    Args:
        address: a cluster's address (``ray start --head`` prints it), ``"auto"`` for the cluster this
            machine belongs to, or None for a local Ray instance of this machine's cores.
        chunk_size: scenarios per task for batch-invariant policies.
        num_cpus: cores of a local instance (None: all); ignored with ``address``.
        runtime_env: Ray's runtime environment for the workers (environment variables, say).
    """

    def __init__(self, address: str | None = None, chunk_size: int = DEFAULT_CHUNK, num_cpus: int | None = None,
                 runtime_env: dict[str, Any] | None = None) -> None:
        if chunk_size < 1:
            raise ValueError(f"chunk_size = {chunk_size}: allowed >= 1")
        self.chunk_size = chunk_size
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"address": address, "runtime_env": runtime_env, "log_to_driver": False}
            if address is None and num_cpus is not None:
                kwargs["num_cpus"] = num_cpus
            ray.init(**kwargs)
        self._task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(run_chunk)

    def run(self, jobs: Sequence[tuple[str, Policy]], scenarios: Sequence[Scenario], config: DrivelineConfig,
            substep_s: float, protections: Protections, integrator: str = "fixed") -> Iterator[tuple[str, Outcome]]:
        """Submit every chunk of every job at once; yield each policy as soon as all its chunks are in."""
        scenarios = list(scenarios)
        pending: dict[Any, tuple[str, int]] = {}
        parts: dict[str, list[list[dict[str, Any]] | None]] = {}
        failed: dict[str, BaseException] = {}
        for spec, policy in jobs:
            ranges = chunks(policy, len(scenarios), self.chunk_size)
            parts[spec] = [None] * len(ranges)
            for j, r in enumerate(ranges):
                ref = self._task.remote(spec, scenarios[r.start:r.stop], config, substep_s, protections, integrator)
                pending[ref] = (spec, j)
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            spec, j = pending.pop(ready[0])
            try:
                records, files = ray.get(ready[0])
            except Exception as exc:  # the policy raised (retries are for dead workers, not for errors)
                failed.setdefault(spec, _cause(exc))
                records, files = [], {}
            for rel, text in files.items():
                write_cache_file(cache_dir() / rel, text)
            parts[spec][j] = records
            if all(p is not None for p in parts[spec]):
                if spec in failed:
                    yield spec, failed[spec]
                else:
                    yield spec, [r for p in parts[spec] for r in p or []]


def _cause(exc: BaseException) -> BaseException:
    """The policy's own exception inside Ray's ``RayTaskError``."""
    cause = getattr(exc, "cause", None)
    return cause if isinstance(cause, BaseException) else exc

