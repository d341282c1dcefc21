"""The vi-heavy preset: VehicleInterfaces' heavy all-drive vehicle, as its source publishes it."""

import numpy as np
import pytest

from tcenv import units
from tcenv.config.driveline import read_engine_csv
from tcenv.config.presets import load_preset
from tcenv.config.suites import load_suite
from tcenv.paths import DATA_DIR

# Task/AllDriveVehicleWithAT.mo's engineTable as published (rpm, N*m), copied here by hand
PUBLISHED_PEAK_NM = 2282.0
PUBLISHED_POINTS = {900.0: 1903.0, 1000.0: 2138.0, 1200.0: 2282.0, 1500.0: 2282.0}


def test_the_engine_delivers_the_published_curve():
    speed, torque, loss = read_engine_csv(DATA_DIR / "engine_vehicleinterfaces.csv")
    assert loss is None and max(torque) == PUBLISHED_PEAK_NM
    engine = load_preset("vi-heavy").build().engine
    for rpm, nm in PUBLISHED_POINTS.items():
        # the source's curve is the torque delivered to the converter: the preset's friction is zero
        assert float(engine.full_load_torque(units.rpm_to_rad_s(rpm))) == pytest.approx(nm, rel=1e-9)
    assert np.all(np.diff(speed) > 0)


def test_its_suite_is_sized_to_its_top_speed():
    from tcenv.analysis.tractive import TopSpeed

    d = load_preset("vi-heavy").build()
    road = d.soil("road")
    top_kmh = 3.6 * TopSpeed(d)(d.body.mass, 0.0, road.rolling_coefficient, road.adhesion)
    suite = load_suite("hauler")
    assert suite.preset == "vi-heavy"
    level = [s.target_speed_kmh for s in load_suite("default").scenarios if s.grade_pct == 0 and s.soil == "road"]
    # the default suite's level-road targets lie beyond its reach, the hauler suite's below it
    assert max(s.target_speed_kmh for s in suite.scenarios) < top_kmh < min(level)


def test_a_net_torque_table_needs_a_table_engine():
    from tcenv.config.driveline import EngineConfig
    from tcenv.config.fields import ConfigError

    with pytest.raises(ConfigError, match=r"engine\.table_torque is only allowed with engine\.model = 'table'"):
        EngineConfig(max_power_kw=195.0, rated_speed_rpm=2300.0, high_idle_rpm=2530.0,
                     friction_speed_rpm=(0.0, 2800.0), friction_torque_nm=(0.0, 80.0), table_torque="net")
