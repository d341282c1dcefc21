"""Training sweeps as Ray Tune trials: several seeds, or a grid of hyperparameters, on a cluster.

``sweep(trial, grid, out)``: one Tune trial per point of the grid (``tune.grid_search`` over every key),
each on one core (numba and torch pinned to one thread). ``trial(point)`` does the work (``tcenv train
--ray`` trains one run into its own directory, with the artifacts of ``tcenv train``) and returns its
figures, which Tune reports. Tune's own records go to ``out/tune``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import ray
from ray import tune

from agents.cluster.bench import pin_threads

Trial = Callable[[dict[str, Any]], dict[str, Any]]


def sweep(trial: Trial, grid: Mapping[str, Sequence[Any]], out: Path, address: str | None = None,
          num_cpus: int | None = None, cpus_per_trial: int = 1) -> list[dict[str, Any]]:
    """Run ``trial`` on every point of ``grid``; returns each point with the figures its trial returned.

    Args:
        trial: the work of one point; runs in a Tune worker (it is sent there by value, so its module
            must be importable there, as tcenv's are where tcenv is installed).
        grid: values per key; the trials are their product.
        out: the sweep's directory (Tune's records in ``out/tune``).
        address: a cluster's address, ``"auto"``, or None for a local instance.
        num_cpus: cores of a local instance (None: all).
        cpus_per_trial: cores reserved per trial.
    """
    if not grid:
        raise ValueError("sweep: the grid is empty")
    started = not ray.is_initialized()
    if started:
        kwargs: dict[str, Any] = {"address": address, "log_to_driver": False}
        if address is None and num_cpus is not None:
            kwargs["num_cpus"] = num_cpus
        ray.init(**kwargs)
    try:
        return _fit(trial, grid, out, cpus_per_trial)
    finally:
        if started:  # a Ray instance this call started ends with it; a caller's own stays up
            ray.shutdown()


def _fit(trial: Trial, grid: Mapping[str, Sequence[Any]], out: Path, cpus_per_trial: int) -> list[dict[str, Any]]:
    """The Tune run of ``sweep`` on the Ray instance already up."""

    def trainable(point: dict[str, Any]) -> None:
        pin_threads()
        tune.report(dict(trial(point)))

    tuner = tune.Tuner(
        tune.with_resources(trainable, {"cpu": cpus_per_trial}),
        param_space={k: tune.grid_search(list(v)) for k, v in grid.items()},
        run_config=tune.RunConfig(storage_path=str(Path(out).resolve() / "tune"), name="sweep", verbose=0),
    )
    results = tuner.fit()
    rows = []
    for i in range(len(results)):
        r = results[i]
        if r.error is not None:
            raise RuntimeError(f"trial {r.config} failed: {r.error}") from r.error
        rows.append({**(r.config or {}), **(r.metrics or {})})
    return sorted(rows, key=lambda row: [str(row[k]) for k in grid])
