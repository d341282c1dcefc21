"""agents.rl.selection: how a run's best model is ranked on the validation set."""

import pytest

from agents.rl.selection import SELECT_ON, selection_key


def test_each_criterion_ranks_by_its_own_figure():
    fast_with_a_failure = (8.9, 127, 0.5)  # mean time s, targets reached, mean per-scenario gap %
    slower_reaching_all = (9.0, 128, 0.9)
    rank = {c: min((fast_with_a_failure, slower_reaching_all), key=lambda e, c=c: selection_key(c, *e))
            for c in SELECT_ON}
    assert rank == {"mean_time": fast_with_a_failure, "mean_scenario_gap": fast_with_a_failure,
                    "reached_then_gap": slower_reaching_all}
    # equal targets reached: the gap decides
    assert selection_key("reached_then_gap", 9.5, 127, 0.4) < selection_key("reached_then_gap", 8.0, 127, 0.6)


def test_an_unknown_criterion_names_the_allowed_ones():
    with pytest.raises(ValueError, match="allowed mean_time, mean_scenario_gap, reached_then_gap"):
        selection_key("fastest", 9.0, 128, 1.0)
