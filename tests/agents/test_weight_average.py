"""agents.rl.weight_average: torch's EMA of the weights, swapped in and out of the live module exactly."""

import pytest
import torch

from agents.rl.weight_average import WeightAverage


def test_the_average_is_the_ema_of_the_updates_and_the_live_weights_come_back_bit_for_bit():
    net = torch.nn.Linear(3, 2)
    avg = WeightAverage(net, decay=0.5)
    with avg.swapped_in() as m:  # nothing averaged yet: the live weights
        assert m is net
    for value in (1.0, 3.0, 7.0):
        with torch.no_grad():
            net.weight.fill_(value)
        avg.update()
    live = net.weight.detach().clone()
    with avg.swapped_in():
        # the first update copies (1), then 0.5 * 1 + 0.5 * 3 = 2, then 0.5 * 2 + 0.5 * 7 = 4.5
        assert torch.allclose(net.weight, torch.full((2, 3), 4.5))
    assert torch.equal(net.weight, live)
    with pytest.raises(RuntimeError), avg.swapped_in():  # restored after an error inside too
        raise RuntimeError
    assert torch.equal(net.weight, live)


@pytest.mark.parametrize("decay", [0.0, 1.0, -0.1])
def test_a_decay_outside_0_1_is_refused(decay):
    with pytest.raises(ValueError, match="0 < decay < 1"):
        WeightAverage(torch.nn.Linear(1, 1), decay)
