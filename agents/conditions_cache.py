"""One memo for the per-scenario steady-state schedules of the rule-based policies.

``paper``, ``tractive-optimal`` and ``tractive-envelope`` derive their speeds from the steady-state
analysis of a vehicle's driving conditions, which costs milliseconds where a run step costs
microseconds, and a suite repeats conditions. Every one of them keys its memo the same way: the
driveline preset (its full mapping, so an edited preset never reuses another's numbers) and the
vehicle's ``tcenv.sim.simulator.Conditions``.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Generic, TypeVar

from tcenv.config.driveline import DrivelineConfig
from tcenv.sim.simulator import Conditions, Simulator

T = TypeVar("T")


def preset_key(config: DrivelineConfig) -> str:
    """The preset part of a memo key: its full mapping as canonical JSON."""
    return json.dumps(config.to_mapping(), sort_keys=True)


class ConditionsCache(Generic[T]):
    """A memo of ``compute(sim, conditions)`` per distinct ``(preset_key, Conditions)``.

    ``cache(sim)``: ``compute(sim, conditions)`` for every vehicle of ``sim``, each distinct
    ``(preset_key, Conditions)`` once.
    """

    def __init__(self, compute: Callable[[Simulator, Conditions], T]) -> None:
        self.compute = compute
        self._memo: dict[tuple[str, Conditions], T] = {}

    def __call__(self, sim: Simulator) -> list[T]:
        preset = preset_key(sim.config)
        out = []
        for k in range(sim.n):
            cond = sim.conditions(k)
            if (preset, cond) not in self._memo:
                self._memo[preset, cond] = self.compute(sim, cond)
            out.append(self._memo[preset, cond])
        return out
