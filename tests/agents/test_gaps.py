"""The two gap figures against hand calculations."""

import pytest

from agents.gaps import (
    gap_of_mean_time_pct,
    gaps,
    largest_after_first_within,
    mean_scenario_gap_pct,
    scenario_gaps_pct,
    scenarios_over_pct,
)


def test_a_short_scenario_counts_as_much_as_a_long_one():
    # a 60 s scenario run 1 % slow and a 5 s one run 10 % slow
    times, oracle = [60.6, 5.5], [60.0, 5.0]
    # gap of the mean time: 66.1 / 65 - 1 = 1.692 %; the mean of the per-scenario gaps: (1 + 10) / 2 = 5.5 %
    assert gap_of_mean_time_pct(times, oracle) == pytest.approx(100 * (66.1 / 65.0 - 1))
    assert mean_scenario_gap_pct(times, oracle) == pytest.approx(5.5)
    assert scenario_gaps_pct(times, oracle) == pytest.approx([1.0, 10.0])
    assert gaps(times, oracle) == {"mean_time_s": pytest.approx(33.05),
                                   "gap_mean_time_pct": pytest.approx(1.6923, abs=1e-4),
                                   "mean_scenario_gap_pct": pytest.approx(5.5)}


def test_equal_times_have_no_gap():
    assert gap_of_mean_time_pct([3.0, 7.0], [3.0, 7.0]) == 0.0 == mean_scenario_gap_pct([3.0, 7.0], [3.0, 7.0])


def test_largest_after_first_within_reads_only_the_evaluations_after_the_first_within():
    curve = [(1, 1, 9.0), (2, 2, 1.9), (3, 3, 2.4), (4, 4, 1.0), (5, 5, 2.1)]
    assert largest_after_first_within(curve, 2.0) == 2.4  # the 9 % before the first within 2 % does not count
    assert largest_after_first_within(curve, 1.0) == 2.1
    assert largest_after_first_within(curve, 0.5) is None  # never within 0.5 %
    assert largest_after_first_within(curve[:2], 2.0) is None  # nothing after it


def test_scenarios_over_counts_each_scenario_past_the_goal_once_however_far():
    # 9 % and 2 % slow are within the goal; 10.5 % and a failure at the 60 s limit (1100 %) are over it
    times, oracle = [10.9, 22.1, 60.0, 5.1], [10.0, 20.0, 5.0, 5.0]
    assert scenarios_over_pct(times, oracle) == 2
    assert scenarios_over_pct(times, oracle, pct=5.0) == 3
    # a scenario that the oracle fails too counts at the limit for both: 0 %, not over
    assert scenarios_over_pct([60.0], [60.0]) == 0
