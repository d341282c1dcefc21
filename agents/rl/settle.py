"""Settling a run once its learning curve first gets close to the oracle: a smaller learning rate or entropy bonus.

An option of issue 27's lever 3 (a steadier learning curve). On the recipe the validation figure first gets
within 2 % of the oracle at about 0.8 M steps and then jumps back over 2 % in the next 0.2-0.8 M steps
(docs/results.md, 0.19.0 and 0.20.0). A schedule fixed in advance cannot know when that happens (RL Zoo's
linear decay of the learning rate from the start settled higher, 0.18.0); this one waits for the curve: the
run trains with its own settings until the first validation figure within ``within_pct`` (by default the
stability goal's threshold, ``agents.gaps.STABILITY_WITHIN_PCT``), then every later update takes
``lr_factor`` of the learning rate and ``ent_factor`` of the entropy coefficient.

Why the entropy bonus: the recipe needs it early (without it one seed of three stayed in 2nd gear, 0.8.0),
but it also holds near-tied actions near-tied, and the deterministic policy that validation runs is their
argmax, which flips between tied actions from one update to the next. Once the policy drives within 2 % of
the oracle there is no collapse left to prevent.

Measured on the recipe (docs/results.md 0.21.0): the first figure within 2 % is a dip, and the jump after it
comes whatever the next updates' rate or bonus; alone neither settling meets the goal. With a learning rate
of 1e-3 until then and the weights' average (``agents.rl.weight_average``) it holds in two seeds of three;
that combination (``--settle-lr 0.3``) is the README's recipe since 0.22.0.

``Settle`` is the trigger (``observe`` takes each validation figure); ``Settle.schedule`` wraps an SB3
learning-rate schedule (a callable of the progress remaining, 1 -> 0, as ``BaseAlgorithm.lr_schedule``),
which the algorithm applies at each update; ``Settle.ent_coef`` is the coefficient to set after the trigger.
"""

from __future__ import annotations

from collections.abc import Callable

from agents.gaps import STABILITY_WITHIN_PCT


class Settle:
    """``lr_factor`` of the learning rate and ``ent_factor`` of the entropy bonus after the first figure within."""

    def __init__(self, lr_factor: float = 1.0, ent_factor: float = 1.0,
                 within_pct: float = STABILITY_WITHIN_PCT) -> None:
        if not 0.0 < lr_factor <= 1.0:
            raise ValueError(f"settle lr_factor = {lr_factor}: allowed 0 < lr_factor <= 1 (of the learning rate)")
        if not 0.0 <= ent_factor <= 1.0:
            raise ValueError(f"settle ent_factor = {ent_factor}: allowed 0 <= ent_factor <= 1 (of the entropy "
                             "coefficient)")
        if lr_factor == 1.0 and ent_factor == 1.0:
            raise ValueError("settle: lr_factor = ent_factor = 1 settles nothing; give one below 1")
        if not within_pct > 0.0:
            raise ValueError(f"settle within_pct = {within_pct}: allowed > 0 (% of the oracle's time)")
        self.lr_factor, self.ent_factor, self.within_pct = lr_factor, ent_factor, within_pct
        self.settled_at: int | None = None  # the timesteps of the validation that settled the run

    def observe(self, gap_pct: float, timesteps: int) -> bool:
        """One validation figure (%) after ``timesteps``; True where it is the one that settles the run."""
        if self.settled_at is None and gap_pct <= self.within_pct:
            self.settled_at = timesteps
            return True
        return False

    def schedule(self, base: Callable[[float], float]) -> SettlingSchedule:
        """``base``, an SB3 learning-rate schedule, times ``lr_factor`` once settled."""
        return SettlingSchedule(base, self)

    def ent_coef(self, base: float) -> float:
        """The entropy coefficient once settled, of the run's own ``base``."""
        return self.ent_factor * base


class SettlingSchedule:
    """An SB3 learning-rate schedule: ``base(progress)``, times the trigger's ``lr_factor`` once it has settled."""

    def __init__(self, base: Callable[[float], float], trigger: Settle) -> None:
        self.base, self.trigger = base, trigger

    def __call__(self, progress_remaining: float) -> float:
        rate = float(self.base(progress_remaining))
        return rate if self.trigger.settled_at is None else self.trigger.lr_factor * rate
