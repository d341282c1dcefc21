"""An exponential moving average of a policy's weights, the one evaluated and kept in place of the live weights.

An option of issue 27's lever 3 (a steadier learning curve): the deterministic policy a run validates is the
argmax of its action distribution, which can flip between near-tied actions from one PPO update to the next
even where the updates are small (the recipe's approximate KL per update is 0.001-0.005 nats in its first
0.5 M steps). An average over the last updates moves with the training without that jitter; the training
itself is untouched (the average is never trained, nor acted with in the rollouts). On the recipe it
smoothed the curve after 2 M steps but kept its jumps around 1 M steps (docs/results.md 0.20.0): an option,
not the recipe.

The average is torch's ``AveragedModel`` with its EMA rule (``get_ema_multi_avg_fn``): ``W_avg <- decay * W_avg
+ (1 - decay) * W`` once per ``update()`` (once per PPO update in ``scripts/from_scratch.py``), starting
from the weights at the first update. ``swapped_in()`` puts the average into the live module for an
evaluation or a save and restores the live weights exactly afterwards.
"""

from __future__ import annotations

import contextlib
import copy
from collections.abc import Iterator

import torch
from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn


class WeightAverage:
    """The EMA of ``module``'s parameters with ``decay`` per ``update()`` (0 < decay < 1)."""

    def __init__(self, module: torch.nn.Module, decay: float) -> None:
        if not 0.0 < decay < 1.0:
            raise ValueError(f"weight average decay = {decay}: allowed 0 < decay < 1 (per update)")
        self.module, self.decay = module, decay
        self.average = AveragedModel(module, multi_avg_fn=get_ema_multi_avg_fn(decay))
        self.updates = 0

    def update(self) -> None:
        """Average in the module's current parameters (the first call copies them)."""
        self.average.update_parameters(self.module)
        self.updates += 1

    @contextlib.contextmanager
    def swapped_in(self) -> Iterator[torch.nn.Module]:
        """The averaged parameters in the live module for the duration (nothing averaged yet: the live ones)."""
        if self.updates == 0:
            yield self.module
            return
        live = copy.deepcopy(self.module.state_dict())
        self.module.load_state_dict(self.average.module.state_dict())
        try:
            yield self.module
        finally:
            self.module.load_state_dict(live)
