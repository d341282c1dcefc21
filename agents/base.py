"""The interface every shift policy implements.

A policy turns physical readouts of N vehicles (``tcenv.sim.Readout``) into commands
``(N, 3) = [gear 1..6, lock-up 0/1, throttle 0..1]``. ``reset(sim)`` is called at the start of a
run with the simulator (its driveline and scenarios) so that a policy can prepare per-scenario
numbers. The same object drives the simulator (``tcenv.sim.run.accelerate``) and, through the
adapters of the environment layer, the Gymnasium environments and the benchmark.
"""

from __future__ import annotations

import abc

import numpy as np

from tcenv.config.driveline import DrivelineConfig
from tcenv.sim.params import Protections
from tcenv.sim.simulator import Readout, Simulator


class Policy(abc.ABC):
    """Base class of shift policies."""

    name: str = "policy"

    def reset(self, sim: Simulator) -> None:  # noqa: B027 - optional hook
        """Prepare for a run of ``sim``'s scenarios (default: nothing)."""

    def incompatibility(self, config: DrivelineConfig, protections: Protections) -> str | None:
        """Why this policy cannot drive ``config``'s vehicle under these rules, or None if it can.

        Checked before any simulation runs (the benchmark reports such a policy as skipped); a learnt
        policy names its vehicle or rules here. Default: every vehicle, every rule.
        """
        return None

    #: whether a vehicle's commands depend only on its own scenario and readout, not on the others of its
    #: batch: a distributed benchmark may then split the suite into chunks without changing a result.
    #: False by default (one generator for the batch, batched inference whose rounding depends on the
    #: batch size): such a policy runs the whole suite in one task.
    batch_invariant: bool = False

    def fingerprint(self) -> str:
        """What identifies this policy's behaviour beyond its spec (a model file's hash; default none)."""
        return ""

    def cache_files(self) -> dict[str, str]:
        """Files the last run computed for tcenv's on-disk cache, as ``{path relative to the cache: text}``.

        A distributed benchmark writes them on the machine that gathers the results (default: none).
        """
        return {}

    @abc.abstractmethod
    def act(self, readout: Readout) -> np.ndarray:
        """Commands for every vehicle of ``readout``."""

    def __call__(self, readout: Readout) -> np.ndarray:
        return self.act(readout)
