"""The two gap figures of a policy against the oracle, over the same scenarios.

A failed scenario counts as its time limit, in both figures and for both policies.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def gap_of_mean_time_pct(times_s: Sequence[float] | np.ndarray, oracle_s: Sequence[float] | np.ndarray) -> float:
    """``100 * (mean(times) / mean(oracle) - 1)``: long scenarios weigh most."""
    return 100.0 * (float(np.mean(times_s)) / float(np.mean(oracle_s)) - 1.0)


def scenario_gaps_pct(times_s: Sequence[float] | np.ndarray, oracle_s: Sequence[float] | np.ndarray) -> np.ndarray:
    """``100 * (times / oracle - 1)``, a gap per scenario."""
    return 100.0 * (np.asarray(times_s, dtype=float) / np.asarray(oracle_s, dtype=float) - 1.0)


def mean_scenario_gap_pct(times_s: Sequence[float] | np.ndarray, oracle_s: Sequence[float] | np.ndarray) -> float:
    """The mean of ``scenario_gaps_pct``: every scenario counts equally (short climbs do not hide)."""
    return float(np.mean(scenario_gaps_pct(times_s, oracle_s)))


def gaps(times_s: Sequence[float] | np.ndarray, oracle_s: Sequence[float] | np.ndarray) -> dict[str, float]:
    """Mean time and both gap figures, as the benchmark's summary names them."""
    return {"mean_time_s": float(np.mean(times_s)), "gap_mean_time_pct": gap_of_mean_time_pct(times_s, oracle_s),
            "mean_scenario_gap_pct": mean_scenario_gap_pct(times_s, oracle_s)}


#: the thresholds of a learning curve's steps-to-within figures: a validation set's mean per-scenario gap (%)
WITHIN_PCT = (5.0, 2.0, 1.0)
#: issue 27's newcomer goal: each scenario within this gap (%), counted by ``scenarios_over_pct``
SCENARIO_GOAL_PCT = 10.0
#: issue 27's stability threshold: every evaluation after the curve's first within it stays within it (%)
STABILITY_WITHIN_PCT = 2.0


def scenarios_over_pct(times_s: Sequence[float] | np.ndarray, oracle_s: Sequence[float] | np.ndarray,
                       pct: float = SCENARIO_GOAL_PCT) -> int:
    """How many scenarios are more than ``pct`` per cent slower than the oracle (failures at their time limit).

    The count the mean figures hide: one scenario missed by a hair counts at its time limit, hundreds of per
    cent, as much in the mean as many a few per cent slow; here it is one scenario.
    """
    return int(np.sum(scenario_gaps_pct(times_s, oracle_s) > pct))


def first_within(curve: Sequence[tuple[float, float, float]], pct: float) -> tuple[float, float] | None:
    """``(timesteps, wall s)`` of a learning curve's first evaluation within ``pct`` per scenario, None if none.

    ``curve``: ``(timesteps, wall s, mean per-scenario gap %)`` per evaluation, in order.
    """
    return next(((steps, wall) for steps, wall, gap in curve if gap <= pct), None)


def largest_after_first_within(curve: Sequence[tuple[float, float, float]], pct: float) -> float | None:
    """The largest per-scenario gap (%) of a learning curve's evaluations after its first within ``pct``.

    ``curve`` as ``first_within``'s. None where no evaluation gets within ``pct`` or none comes after it:
    the curve is stable at ``pct`` where the figure is at most ``pct``.
    """
    first = next((i for i, (_, _, gap) in enumerate(curve) if gap <= pct), None)
    later = [] if first is None else [gap for _, _, gap in curve[first + 1:]]
    return max(later) if later else None
