"""tcenv.physics.gearbox.Gearbox: the overall ratios, by hand."""

import numpy as np

from tcenv.physics.gearbox import Gearbox


def test_overall_ratios_are_each_gear_times_the_final_drive():
    gb = Gearbox([4.0, 2.5, 1.0], [0.98, 0.97, 0.99], 6.0, 0.95)
    np.testing.assert_allclose(gb.overall_ratios, [24.0, 15.0, 6.0])  # 4*6, 2.5*6, 1*6
    assert [gb.overall_ratio(g) for g in (1, 2, 3)] == [24.0, 15.0, 6.0]
