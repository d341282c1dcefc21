"""agents.rl.settle: the base schedule until the first figure within the threshold, the factor of it after."""

import pytest

from agents.gaps import STABILITY_WITHIN_PCT
from agents.rl.settle import SettlingSchedule


def test_the_rate_drops_at_the_first_figure_within_and_stays_dropped():
    schedule = SettlingSchedule(lambda progress: 1e-3 * progress, factor=0.25)  # a linear base schedule
    assert schedule.within_pct == STABILITY_WITHIN_PCT == 2.0
    assert not schedule.observe(2.01, 100) and schedule(0.5) == pytest.approx(5e-4)
    assert schedule.observe(2.0, 200) and schedule.settled_at == 200  # "within" includes the threshold
    assert schedule(0.5) == pytest.approx(1.25e-4) and schedule(0.2) == pytest.approx(0.5e-4)  # it scales the base
    assert not schedule.observe(1.0, 300) and not schedule.observe(5.0, 400)  # once; a later jump changes nothing
    assert schedule.settled_at == 200 and schedule(0.5) == pytest.approx(1.25e-4)


@pytest.mark.parametrize(("factor", "within", "message"), [(0.0, 2.0, "0 < factor < 1"), (1.0, 2.0, "0 < factor < 1"),
                                                           (0.5, 0.0, "within_pct = 0.0: allowed > 0")])
def test_out_of_range_settings_are_refused(factor, within, message):
    with pytest.raises(ValueError, match=message):
        SettlingSchedule(lambda progress: 3e-4, factor, within)
