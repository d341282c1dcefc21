"""The one memo of the rule-based policies' steady-state schedules."""

import numpy as np

from agents.baselines.paper import PaperPolicy
from agents.baselines.tractive_envelope import TractiveEnvelopePolicy
from agents.baselines.tractive_optimal import TractiveOptimalPolicy
from agents.conditions_cache import ConditionsCache
from tcenv.config.scenario import Scenario
from tcenv.sim.simulator import Conditions, Simulator


def test_each_distinct_conditions_is_computed_once():
    calls = []
    cache = ConditionsCache(lambda sim, c: calls.append(c) or c.slope_rad)
    sim = Simulator("paper-14t", n=4)
    sim.reset([Scenario(grade_pct=10), Scenario(grade_pct=0), Scenario(grade_pct=10), Scenario(grade_pct=0)])
    first = cache(sim)
    assert first == [np.arctan(0.1), 0.0, np.arctan(0.1), 0.0]
    assert len(calls) == 2
    cache(sim)
    assert len(calls) == 2  # a second run of the same conditions computes nothing


def test_conditions_are_the_scenarios_physics():
    sim = Simulator("paper-14t", n=1)
    d = sim.driveline
    sim.reset([Scenario(grade_pct=20, soil="soft", payload_kg=3000.0)])
    c = sim.conditions(0)
    soft = d.soil("soft")
    assert c == Conditions(d.body.mass + 3000.0, float(np.arctan(0.2)), soft.rolling_coefficient, soft.adhesion)


def test_the_memo_keys_on_the_preset_too():
    # one policy object run on two vehicles with the same scenario must not reuse the first one's schedule
    for policy in (TractiveEnvelopePolicy(), TractiveOptimalPolicy(), PaperPolicy()):
        speeds = []
        for preset in ("paper-14t", "fmtv"):
            sim = Simulator(preset, n=1)
            sim.reset([Scenario(grade_pct=5, target_speed_kmh=40)])
            policy.reset(sim)
            speeds.append(np.copy(policy._lockup_v if isinstance(policy, PaperPolicy) else policy.upshift_kmh))
        assert not np.array_equal(speeds[0], speeds[1]), policy.name
