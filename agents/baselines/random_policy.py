"""A floor: random gear and lock-up commands at full throttle, seeded."""

from __future__ import annotations

import numpy as np

from agents.base import Policy
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.simulator import Readout, Simulator


class RandomPolicy(Policy):
    """Every ``period_s`` a random gear (1..N_GEARS) and lock-up state; full throttle. Deterministic per seed."""

    name = "random"

    def __init__(self, seed: int = 0, period_s: float = 1.0) -> None:
        self.seed = seed
        self.period_s = period_s
        self._rng = np.random.default_rng(seed)
        self._cmd = np.zeros((0, 3))
        self._next = np.zeros(0)

    def reset(self, sim: Simulator) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._cmd = np.tile([1.0, 0.0, 1.0], (sim.n, 1))
        self._next = np.zeros(sim.n)

    def act(self, readout: Readout) -> np.ndarray:
        n = readout.speed.size
        if self._cmd.shape[0] != n:
            self._cmd = np.tile([1.0, 0.0, 1.0], (n, 1))
            self._next = np.zeros(n)
        due = readout.time >= self._next - 1e-9
        k = int(due.sum())
        if k:
            self._cmd[due, 0] = self._rng.integers(1, N_GEARS + 1, k)
            self._cmd[due, 1] = self._rng.integers(0, 2, k)
            self._next[due] = readout.time[due] + self.period_s
        return self._cmd.copy()
