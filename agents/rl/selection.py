"""How a training run's best model is chosen on the validation set: the figures and their ranking."""

from __future__ import annotations

#: the validation figures that can pick a run's best model, the default of ``scripts/from_scratch.py`` first;
#: "reached_then_gap": the most targets reached, then the lowest mean per-scenario gap (a failure of a long run
#: costs that gap little: at a 60 s limit, the failure of a run the oracle makes in 56 s counts +7 %)
SELECT_ON = ("mean_time", "mean_scenario_gap", "reached_then_gap")


def selection_key(select_on: str, mean_time_s: float, reached: float,
                  mean_scenario_gap_pct: float) -> tuple[float, float]:
    """The key by which ``select_on`` ranks one evaluation on the validation set: the lowest is the best."""
    if select_on == "mean_time":
        return (float(mean_time_s), 0.0)
    if select_on == "mean_scenario_gap":
        return (float(mean_scenario_gap_pct), 0.0)
    if select_on == "reached_then_gap":
        return (-float(reached), float(mean_scenario_gap_pct))
    raise ValueError(f"select_on = {select_on!r}: allowed {', '.join(SELECT_ON)}")
