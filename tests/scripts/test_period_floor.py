"""scripts/period_floor.py: blocked command sequences and the search over them."""

import numpy as np
from script_module import load_script

from tcenv.config.scenario import Scenario
from tcenv.sim.run import replay
from tcenv.sim.simulator import Simulator


def _sequence():
    # 1st gear on the converter for 1.3 s, lock-up at 1.3 s, 2nd gear from 2.6 s: changes off the 0.5 s grid
    c = np.zeros((40, 3))
    c[:, 0], c[:, 2] = 1, 1.0
    c[13:, 1] = 1
    c[26:, 0] = 2
    return c


def test_blocks_hold_each_command_for_the_block():
    pf = load_script("period_floor")
    c = _sequence()
    first, last = pf.blocked_starts(c, 5)
    assert first.shape == last.shape == (10, 3)
    # a block takes its first period's command, or its last one's; both are constant over the block
    np.testing.assert_array_equal(first[:8], c[::5])
    np.testing.assert_array_equal(last[:8], c[4::5])
    e = pf.expand(first, 5)
    assert e.shape == (50, 3) and all((e[5 * k:5 * k + 5] == first[k]).all() for k in range(10))
    # block 1 is the sequence itself
    np.testing.assert_array_equal(pf.expand(pf.blocked_starts(c, 1)[0], 1)[:40], c)


def test_search_is_never_slower_than_its_starts():
    pf = load_script("period_floor")
    sc = Scenario(target_speed_kmh=15.0)
    sim = Simulator("paper-14t", n=pf.BATCH, substep_s=0.005, protections=True)
    starts = pf.blocked_starts(_sequence(), 5)
    cmds = np.stack([pf.expand(s, 5) for s in starts], axis=1)
    t_starts, _ = replay(Simulator("paper-14t", n=2, substep_s=0.005, protections=True), [sc] * 2, cmds, 0.1)
    best, blocks = pf.block_search(sim, sc, starts, 5, max_rounds=3)
    assert np.isfinite(best) and best <= np.nanmin(t_starts) + 1e-12
    # the sequence found drives in that time
    assert pf.replay_each(sim, sc, [pf.expand(blocks, 5)])[0] == best


def test_engage_offsets_move_each_engagement_inside_the_blocks_around_it():
    pf = load_script("period_floor")
    sc = Scenario(target_speed_kmh=15.0)
    sim = Simulator("paper-14t", n=pf.BATCH, substep_s=0.005, protections=True)
    blocks = pf.blocked_starts(_sequence(), 5)[0]  # the lock-up from the block at 1.5 s (its first period's)
    seq = pf.expand(blocks, 5)
    assert seq[14, 1] == 0 and seq[15, 1] == 1
    # one round by hand: the engagement at 1.5 s from 1.1 ... 1.9 s, every other command as it was
    by_hand = []
    for start in [11, 12, 13, 14, 16, 17, 18, 19]:
        s = seq.copy()
        s[:, 1] = (np.arange(len(s)) >= start).astype(float)
        by_hand.append(s)
    expected = min(float(np.nanmin(pf.replay_each(sim, sc, by_hand))), float(pf.replay_each(sim, sc, [seq])[0]))
    assert pf.engage_offset_search(sim, sc, blocks, 5, max_rounds=1) == expected
    assert expected < pf.replay_each(sim, sc, [seq])[0]  # some offset pays on this sequence
    # one delay only, 0.2 s: the engagement from 1.2 s (brought forward) or 1.7 s (delayed)
    times = pf.replay_each(sim, sc, [by_hand[1], by_hand[5]])
    only = min(float(np.nanmin(times)), float(pf.replay_each(sim, sc, [seq])[0]))
    assert pf.engage_offset_search(sim, sc, blocks, 5, max_rounds=1, delays=[2]) == only


def test_a_start_that_reaches_nothing_once_blocked_hides_no_other():
    pf = load_script("period_floor")
    sc = Scenario(target_speed_kmh=15.0)
    sim = Simulator("paper-14t", n=pf.BATCH, substep_s=0.005, protections=True)
    idle = _sequence()
    idle[:, 2] = 0.0  # closed throttle: never reaches the target, blocked or not
    assert np.isnan(pf.replay_each(sim, sc, [pf.expand(pf.blocked_starts(idle, 5)[0], 5)])[0])
    alone = pf.block_search(sim, sc, pf.blocked_starts(_sequence(), 5), 5)
    t, blocks = pf.fastest_blocked(sim, sc, [idle, _sequence()], 5)
    assert np.isfinite(t) and t == alone[0]
    np.testing.assert_array_equal(blocks, alone[1])
    assert pf.fastest_blocked(sim, sc, [_sequence(), idle], 5)[0] == alone[0]


def test_a_vehicle_set_runs_each_member():
    pf = load_script("period_floor")
    assert [label for label, _ in pf.vehicles_of("paper-14t", None)] == ["paper-14t"]
    members = pf.vehicles_of("paper-14t", "haulers")
    assert [label for label, _ in members] == [f"haulers-{k:03d}" for k in range(8)]
    assert all(cfg.name == label and cfg.vehicle.mass_kg >= 5 * 14000 for label, cfg in members)
