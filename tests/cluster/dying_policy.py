"""A policy whose worker process dies the first time it runs: the test of Ray's task retries imports it."""

from __future__ import annotations

import os
from pathlib import Path

from agents.baselines.paper import PaperPolicy
from tcenv.sim.simulator import Simulator

#: the file whose absence kills the process (set by the test, in the workers' environment)
MARKER_ENV = "TCENV_TEST_DIE_ONCE"


class DyingOncePolicy(PaperPolicy):
    """The paper's schedule; ``reset`` kills its own process if the marker file does not exist yet."""

    name = "dying-once"

    def reset(self, sim: Simulator) -> None:
        marker = Path(os.environ[MARKER_ENV])
        if not marker.exists():
            marker.write_text(str(os.getpid()))
            os._exit(1)  # a worker that dies mid-run, as a killed or crashed node does
        super().reset(sim)


class RaisingPolicy(PaperPolicy):
    """A policy whose run raises (a bug in a user's policy): the benchmark skips it and keeps the others."""

    name = "raising"

    def reset(self, sim: Simulator) -> None:
        raise RuntimeError("a policy that fails")
