"""Road loads of tcenv/physics/vehicle.py by hand, and the simulator's use of them against hand values.

Numbers of the paper-14t preset: m = 14 000 kg, g = 9.81 m/s^2, so m g = 137 340 N; rho = 1.2 kg/m^3,
CdA = 5.0 m^2, r = 0.55 m. A grade of 10 % is alpha = atan(0.1), with sin(alpha) = 0.1/sqrt(1.01) =
0.0995037190 and cos(alpha) = 1/sqrt(1.01) = 0.9950371902.
"""

import math

import numpy as np
import pytest

from tcenv.config.scenario import Scenario
from tcenv.physics import vehicle as veh
from tcenv.sim.simulator import Simulator

M, G, RHO, CDA, R = 14000.0, 9.81, 1.2, 5.0, 0.55
MG = 137340.0  # N
ALPHA_10 = math.atan(0.1)


def test_grade_force_by_hand():
    # 137 340 N * 0.0995037190 = 13 665.84 N downhill component on a 10 % grade
    assert veh.grade_force(M, G, ALPHA_10) == pytest.approx(13665.84, abs=0.01)
    # not the small-angle tan: m g * 0.1 = 13 734 N would be 68 N too much
    assert abs(veh.grade_force(M, G, ALPHA_10) - 0.1 * MG) > 60.0
    # signs: it resists a climb (positive) and pushes downhill (negative); nothing on the level
    assert veh.grade_force(M, G, -ALPHA_10) == pytest.approx(-13665.84, abs=0.01)
    assert veh.grade_force(M, G, 0.0) == 0.0
    # a vertical wall: all of the weight
    assert veh.grade_force(M, G, math.pi / 2) == pytest.approx(MG, rel=1e-15)


def test_rolling_resistance_by_hand():
    # f m g cos(alpha): 0.015 * 137 340 N = 2060.10 N on the level, * 0.9950371902 = 2049.88 N at 10 %
    assert veh.rolling_resistance(0.015, M, G, 0.0) == pytest.approx(2060.10, abs=1e-9)
    assert veh.rolling_resistance(0.015, M, G, ALPHA_10) == pytest.approx(2049.876, abs=1e-3)
    # a magnitude: the same up and down the hill (cos is even)
    assert veh.rolling_resistance(0.015, M, G, -ALPHA_10) == veh.rolling_resistance(0.015, M, G, ALPHA_10)
    # soft soil, f = 0.1: 0.1 * cos(atan 0.1) = sin(atan 0.1), so it equals the grade force, 13 665.84 N
    assert veh.rolling_resistance(0.1, M, G, ALPHA_10) == pytest.approx(13665.84, abs=0.01)
    assert veh.rolling_resistance(0.0, M, G, ALPHA_10) == 0.0


def test_aero_drag_by_hand():
    # 0.5 rho CdA v^2: 0.5 * 1.2 * 5.0 * 20^2 = 1200 N at 72 km/h, 0.5 * 1.2 * 5.0 * 25^2 = 1875 N at 90 km/h
    assert veh.aero_drag(RHO, CDA, 20.0) == pytest.approx(1200.0, rel=1e-15)
    assert veh.aero_drag(RHO, CDA, 25.0) == pytest.approx(1875.0, rel=1e-15)
    # signed with the speed (no wind): rolling backwards it pushes forwards; nothing at rest
    assert veh.aero_drag(RHO, CDA, -20.0) == pytest.approx(-1200.0, rel=1e-15)
    assert veh.aero_drag(RHO, CDA, 0.0) == 0.0
    # quadratic: doubling the speed quadruples it
    assert veh.aero_drag(RHO, CDA, 40.0) == pytest.approx(4 * 1200.0, rel=1e-15)


def test_adhesion_limit_by_hand():
    # phi m g cos(alpha): 0.8 * 137 340 N = 109 872 N on the level, * 0.9950371902 = 109 326.72 N at 10 %
    assert veh.adhesion_limit(0.8, M, G, 0.0) == pytest.approx(109872.0, abs=1e-9)
    assert veh.adhesion_limit(0.8, M, G, ALPHA_10) == pytest.approx(109326.73, abs=0.01)
    assert veh.adhesion_limit(0.8, M, G, -ALPHA_10) == veh.adhesion_limit(0.8, M, G, ALPHA_10)
    assert veh.adhesion_limit(0.0, M, G, ALPHA_10) == 0.0  # ice without grip
    assert abs(veh.adhesion_limit(0.8, M, G, math.pi / 2)) < 1e-9 * MG  # a wall: no normal force


def test_road_load_is_rolling_plus_grade_plus_aero():
    # 2049.876 + 13 665.84 + 1200 = 16 915.72 N at 20 m/s on 10 %; at rest only rolling + grade
    assert veh.road_load(20.0, 0.015, M, G, ALPHA_10, RHO, CDA) == pytest.approx(16915.72, abs=0.01)
    assert veh.road_load(0.0, 0.015, M, G, ALPHA_10, RHO, CDA) == pytest.approx(15715.72, abs=0.01)
    assert veh.road_load(0.0, 0.015, M, G, 0.0, RHO, CDA) == pytest.approx(2060.10, abs=1e-9)
    # downhill at 6.5 % the grade pulls more than rolling resistance: the load is negative at rest
    assert veh.road_load(0.0, 0.015, M, G, -math.atan(0.065), RHO, CDA) < 0.0


def test_equivalent_mass_with_the_converter_open():
    # m + (J_w + J_t (ig i0)^2) / r^2 with ig i0 = 3.49 * 7.2 = 25.128:
    # 14 000 + (150 + 0.3 * 25.128^2) / 0.55^2 = 14 000 + 339.43 / 0.3025 = 14 000 + 1122.07 kg;
    # the engine (2.6 kg m^2 with the impeller) only joins when the lock-up is closed
    ratio = 3.49 * 7.2
    assert veh.equivalent_mass(M, R, 150.0, 0.3, 2.6, ratio, False) == pytest.approx(14000 + 1122.07, abs=0.01)
    assert veh.equivalent_mass(M, R, 150.0, 0.3, 2.6, ratio, True) == pytest.approx(
        14000 + (150 + 2.9 * ratio**2) / R**2, rel=1e-15)


def _run(sim, commands, dt, steps):
    """Advance in steps of ``dt`` seconds; the trace of the vehicle speed (m/s), start included."""
    v = [sim.readout().speed[0]]
    for _ in range(steps):
        sim.advance(commands, dt)
        v.append(sim.readout().speed[0])
    return np.array(v)


@pytest.fixture(scope="module")
def climb_in_4th():
    """10 s at full throttle in 4th gear, lock-up closed, up 5 % from 50 km/h (no shifts, no slip)."""
    sim = Simulator("paper-14t", n=1)
    sim.reset(Scenario(grade_pct=5.0, start_speed_kmh=50.0, start_gear=4, target_speed_kmh=150.0), lockup=True)
    v = _run(sim, np.array([4, 1.0, 1.0]), 0.01, 1000)
    return sim, v


def test_kernel_aero_loss_is_the_integral_of_drag_power(climb_in_4th):
    """aero_loss = integral of 0.5 rho CdA v^3 dt over the trace (trapezoid on 0.01 s, v is smooth)."""
    sim, v = climb_in_4th
    p_aero = 0.5 * RHO * CDA * v**3
    work = float(np.sum(0.5 * (p_aero[1:] + p_aero[:-1])) * 0.01)
    assert work > 5e4  # about 87.5 kJ: 10 s at ~1.5 kN and ~14 m/s
    assert sim.energy_audit()["aero_loss"][0] == pytest.approx(work, rel=1e-6)


def test_kernel_rolling_loss_is_rolling_force_times_distance(climb_in_4th):
    """Rolling forward all the time: rolling_loss = f m g cos(alpha) * distance, 5 % grade, f = 0.015."""
    sim, v = climb_in_4th
    assert np.all(v > 0)
    f_roll = 0.015 * MG / math.sqrt(1 + 0.05**2)  # 2057.53 N
    distance = float(sim.readout().distance[0])
    assert distance == pytest.approx(float(np.sum(0.5 * (v[1:] + v[:-1])) * 0.01), rel=1e-6)
    assert sim.energy_audit()["rolling_loss"][0] == pytest.approx(f_roll * distance, rel=1e-9)


def test_kernel_tyre_force_is_the_adhesion_limit_while_the_wheels_spin():
    """Pulling away up 5 % on ice (adhesion 0.8 * 0.1): the 1st-gear converter pulls far more than the tyres
    carry, so the wheels spin and the tyre force is phi m g cos(alpha) = 0.08 * 137 340 / sqrt(1.0025) = 10 973.49 N."""
    sim = Simulator("paper-14t", n=1)
    sim.reset(Scenario(grade_pct=5.0, adhesion_scale=0.1, target_speed_kmh=30.0))
    cap = 0.08 * MG / math.sqrt(1 + 0.05**2)
    assert cap == pytest.approx(10973.49, abs=0.01)
    for _ in range(5):
        sim.advance(np.array([1, 0.0, 1.0]), 0.1)
        ro = sim.readout()
        assert ro.wheel_speed[0] * R > ro.speed[0] + 0.1  # spinning
        assert ro.tractive_force[0] == pytest.approx(cap, rel=1e-12)
    # and the vehicle accelerates with what is left of the cap: (cap - rolling - grade) / m, nothing else moves it
    rolling_grade = (0.015 + 0.05) * MG / math.sqrt(1 + 0.05**2)  # 8915.96 N
    assert ro.speed[0] == pytest.approx((cap - rolling_grade) / M * 0.5, rel=1e-3)  # 0.5 s, aero ~1e-4 N


def test_kernel_steady_climb_balances_the_road_load_by_hand():
    """2nd gear locked up 10 % at full throttle settles where the tyre force equals rolling + grade + aero."""
    sim = Simulator("paper-14t", n=1)
    sim.reset(Scenario(grade_pct=10.0, start_speed_kmh=30.0, start_gear=2, target_speed_kmh=150.0), lockup=True)
    for _ in range(900):
        sim.advance(np.array([2, 1.0, 1.0]), 0.1)
    ro = sim.readout()
    v = float(ro.speed[0])
    assert abs(ro.acceleration[0]) < 1e-9  # settled
    # 2049.876 N rolling + 13 665.84 N grade + 0.5 * 1.2 * 5 * v^2 (about 300 N at 10 m/s)
    load = 0.015 * MG / math.sqrt(1.01) + MG * 0.1 / math.sqrt(1.01) + 0.5 * RHO * CDA * v * v
    assert 5.0 < v < 15.0
    assert ro.tractive_force[0] == pytest.approx(load, rel=1e-9)
