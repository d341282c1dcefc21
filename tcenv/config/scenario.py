"""A scenario: where and how an acceleration run starts and when it is done."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from tcenv.config.fields import Config, ConfigError, integer, number, text
from tcenv.physics.gearbox import N_GEARS


@dataclasses.dataclass(frozen=True)
class Scenario(Config):
    """One acceleration task.

    Attributes:
        name: label.
        grade_pct: road grade in % (rise/run * 100), uphill positive.
        soil: a soil of the preset (``road``, ``soft``, ...).
        payload_kg: mass added to the preset's vehicle.
        start_speed_kmh: initial vehicle speed.
        target_speed_kmh: the run is done when the vehicle reaches this speed.
        start_gear: gear at the start (1..6); a rolling start needs a gear that keeps the engine
            between idle and high idle.
        time_limit_s: budget of the run (the env truncates there; a stall is penalised with what is left).
        adhesion_scale: multiplies the soil's adhesion (wet, ice); rolling_scale likewise for rolling resistance.
    """

    section: ClassVar[str] = "scenario"
    name: str = text("scenario", optional=False)
    grade_pct: float = number(0.0, lo=-30.0, hi=100.0, unit="%")
    soil: str = text("road", optional=False)
    payload_kg: float = number(0.0, lo=0.0, hi=100000.0, unit="kg")
    start_speed_kmh: float = number(0.0, lo=0.0, hi=150.0, unit="km/h")
    target_speed_kmh: float = number(40.0, lo=1.0, hi=200.0, unit="km/h")
    start_gear: int = integer(1, lo=1, hi=N_GEARS)
    time_limit_s: float = number(60.0, lo=1.0, hi=3600.0, unit="s")
    adhesion_scale: float = number(1.0, lo=0.0, hi=2.0)
    rolling_scale: float = number(1.0, lo=0.0, hi=10.0)

    def check(self) -> None:
        if self.target_speed_kmh <= self.start_speed_kmh:
            raise ConfigError(f"{self.key('target_speed_kmh')} = {self.target_speed_kmh} is out of range: "
                              f"allowed > start_speed_kmh = {self.start_speed_kmh}")
