"""agents.rl.settle: the run's own settings until the first figure within the threshold, their factors after."""

import pytest

from agents.gaps import STABILITY_WITHIN_PCT
from agents.rl.settle import Settle


def test_the_rate_drops_at_the_first_figure_within_and_stays_dropped():
    trigger = Settle(lr_factor=0.25, ent_factor=0.0)
    schedule = trigger.schedule(lambda progress: 1e-3 * progress)  # a linear base schedule
    assert trigger.within_pct == STABILITY_WITHIN_PCT == 2.0
    assert not trigger.observe(2.01, 100) and schedule(0.5) == pytest.approx(5e-4)
    assert trigger.observe(2.0, 200) and trigger.settled_at == 200  # "within" includes the threshold
    assert schedule(0.5) == pytest.approx(1.25e-4) and schedule(0.2) == pytest.approx(0.5e-4)  # it scales the base
    assert trigger.ent_coef(0.01) == 0.0
    assert not trigger.observe(1.0, 300) and not trigger.observe(5.0, 400)  # once; a later jump changes nothing
    assert trigger.settled_at == 200 and schedule(0.5) == pytest.approx(1.25e-4)


def test_the_entropy_alone_can_settle():
    trigger = Settle(ent_factor=0.1, within_pct=1.0)
    schedule = trigger.schedule(lambda progress: 3e-4)
    assert trigger.observe(0.9, 10) and schedule(0.5) == 3e-4 and trigger.ent_coef(0.01) == pytest.approx(0.001)


@pytest.mark.parametrize(("lr", "ent", "within", "message"), [
    (0.0, 1.0, 2.0, "lr_factor = 0.0: allowed 0 < lr_factor <= 1"),
    (1.5, 1.0, 2.0, "lr_factor = 1.5: allowed 0 < lr_factor <= 1"),
    (1.0, -0.1, 2.0, "ent_factor = -0.1: allowed 0 <= ent_factor <= 1"),
    (1.0, 1.0, 2.0, "settles nothing"),
    (0.5, 1.0, 0.0, "within_pct = 0.0: allowed > 0")])
def test_out_of_range_settings_are_refused(lr, ent, within, message):
    with pytest.raises(ValueError, match=message):
        Settle(lr, ent, within)
