"""A learning rate that drops once the learning curve first gets close to the oracle: the curve then settles.

An option of issue 27's lever 3 (a steadier learning curve). On the recipe the validation figure first gets
within 2 % of the oracle at about 0.8 M steps and then jumps back over 2 % in the next 0.2-0.8 M steps, while
the policy still learns fast at SB3's constant learning rate (docs/results.md, 0.19.0 and 0.20.0). A schedule
fixed in advance cannot know when that happens (RL Zoo's linear decay from the start settled higher, 0.18.0);
this one waits for the curve: the base schedule runs until the first validation figure within ``within_pct``,
then every later update takes ``factor`` times it (by default at the stability goal's threshold,
``agents.gaps.STABILITY_WITHIN_PCT``).

``SettlingSchedule`` is an SB3 learning-rate schedule (a callable of the progress remaining, 1 -> 0, as
``BaseAlgorithm.lr_schedule``), so the algorithm applies it at each update as it applies its own; the run's
validation tells it the figure (``observe``).
"""

from __future__ import annotations

from collections.abc import Callable

from agents.gaps import STABILITY_WITHIN_PCT


class SettlingSchedule:
    """``base(progress)`` until a validation figure within ``within_pct`` (%), ``factor * base(progress)`` after."""

    def __init__(self, base: Callable[[float], float], factor: float, within_pct: float = STABILITY_WITHIN_PCT) -> None:
        if not 0.0 < factor < 1.0:
            raise ValueError(f"settle factor = {factor}: allowed 0 < factor < 1 (of the learning rate)")
        if not within_pct > 0.0:
            raise ValueError(f"settle within_pct = {within_pct}: allowed > 0 (% of the oracle's time)")
        self.base, self.factor, self.within_pct = base, factor, within_pct
        self.settled_at: int | None = None  # the timesteps of the validation that dropped the rate

    def observe(self, gap_pct: float, timesteps: int) -> bool:
        """One validation figure (%) after ``timesteps``; True where it is the one that drops the rate."""
        if self.settled_at is None and gap_pct <= self.within_pct:
            self.settled_at = timesteps
            return True
        return False

    def __call__(self, progress_remaining: float) -> float:
        rate = float(self.base(progress_remaining))
        return rate if self.settled_at is None else self.factor * rate
