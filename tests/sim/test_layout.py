"""The flat-array layout: every index generated from its field tuple, blocks contiguous, sizes right."""

import pytest

from tcenv.physics.gearbox import N_GEARS
from tcenv.sim import layout as L

BLOCKS = [("P", L.P_FIELDS, L.P_INDEX, L.NP), ("X", L.X_FIELDS, L.X_INDEX, L.NX), ("S", L.S_FIELDS, L.S_INDEX, L.NS),
          ("I", L.I_FIELDS, L.I_INDEX, L.NI), ("U", L.U_FIELDS, L.U_INDEX, L.NU)]


@pytest.mark.parametrize(("block", "fields", "index", "size"), BLOCKS, ids=[b[0] for b in BLOCKS])
def test_every_constant_is_its_generated_index(block, fields, index, size):
    at = 0
    for name, width in fields:
        # the module constant of that name is the sum of the widths before it, no gap and no overlap
        assert getattr(L, name) == index[name] == at, name
        at += width
    assert size == at


def test_gear_rows_hold_one_value_per_gear():
    widths = dict(L.P_FIELDS)
    assert widths["P_RATIO"] == widths["P_ETA"] == N_GEARS
    assert L.P_ETA == L.P_RATIO + N_GEARS


def test_columns_rejects_duplicate_names_and_empty_widths():
    with pytest.raises(ValueError, match="unique"):
        L.columns([("A", 1), ("A", 2)])
    with pytest.raises(ValueError, match="widths"):
        L.columns([("A", 0)])


def test_link_constants_follow_the_link_names():
    assert [getattr(L, name) for name in L.LINKS] == list(range(L.N_LINKS))
