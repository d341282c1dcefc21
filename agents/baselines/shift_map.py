"""Shift-map policy: throttle x vehicle-speed lines per gear, read from a TOML file.

File format (``agents/baselines/maps/default.toml`` is the shipped example): ``throttle`` = the throttle points
of every line; ``[upshift]`` ``"g-(g+1)"`` = speeds (km/h) for g = 1..5; ``[downshift]``
``"(g+1)-g"`` = speeds, each below its upshift line (hysteresis); ``[lockup.engage]`` and
``[lockup.release]`` ``"g"`` = speeds for g = 1..6, release below engage. Lines are interpolated
linearly over throttle.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agents.base import Policy
from tcenv.config.fields import ConfigError, reject_unknown
from tcenv.config.presets import read_toml
from tcenv.physics.gearbox import N_GEARS
from tcenv.sim.simulator import Readout

MAPS_DIR = Path(__file__).resolve().parent / "maps"


def _line(data: dict, key: str, where: str, n: int) -> np.ndarray:
    if key not in data:
        raise ConfigError(f"{where}: missing line {key!r}")
    v = data[key]
    if not isinstance(v, list) or len(v) != n or not all(isinstance(x, (int, float)) for x in v):
        raise ConfigError(f"{where}.{key} must be a list of {n} speeds (km/h), one per throttle point, got {v!r}")
    a = np.asarray(v, dtype=float)
    if np.any(a < 0) or np.any(a > 300) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{where}.{key} = {v} is out of range: allowed 0 <= speed <= 300 km/h")
    return a


class ShiftMapPolicy(Policy):
    """Full throttle; gear and lock-up from the map's lines at that throttle, with their hysteresis."""

    name = "shift-map"
    batch_invariant = True  # each vehicle's commands come from its own scenario and readout

    def __init__(self, path: str | Path | None = None, throttle: float = 1.0) -> None:
        p = Path(path) if path is not None else MAPS_DIR / "default.toml"
        if not p.is_file():
            raise ConfigError(f"shift map {str(p)!r} not found")
        data = read_toml(p)
        where = p.name
        def check_keys(mapping: dict, allowed: list[str], section: str) -> None:
            try:
                reject_unknown(mapping, allowed, section)
            except ConfigError as exc:
                raise ConfigError(f"{where}: {exc}") from None

        check_keys(data, ["name", "description", "throttle", "upshift", "downshift", "lockup"], "")
        th = data.get("throttle")
        if not isinstance(th, list) or len(th) < 1 or any(not isinstance(x, (int, float)) for x in th):
            raise ConfigError(f"{where}: 'throttle' must be a list of throttle points in [0, 1]")
        t = np.asarray(th, dtype=float)
        if np.any(np.diff(t) <= 0) or t[0] < 0 or t[-1] > 1:
            raise ConfigError(f"{where}: 'throttle' = {th} is out of range: allowed increasing points in [0, 1]")
        n = t.size
        for sec in ("upshift", "downshift", "lockup"):
            if not isinstance(data.get(sec), dict):
                raise ConfigError(f"{where}: missing table [{sec}]")
        up_keys = [f"{g}-{g + 1}" for g in range(1, N_GEARS)]
        down_keys = [f"{g + 1}-{g}" for g in range(1, N_GEARS)]
        check_keys(data["upshift"], up_keys, "upshift")
        check_keys(data["downshift"], down_keys, "downshift")
        check_keys(data["lockup"], ["engage", "release"], "lockup")
        gears = [str(g) for g in range(1, N_GEARS + 1)]
        for sec in ("engage", "release"):
            if not isinstance(data["lockup"].get(sec), dict):
                raise ConfigError(f"{where}: missing table [lockup.{sec}]")
            check_keys(data["lockup"][sec], gears, f"lockup.{sec}")
        up = np.array([_line(data["upshift"], k, f"{where}.upshift", n) for k in up_keys])
        down = np.array([_line(data["downshift"], k, f"{where}.downshift", n) for k in down_keys])
        eng = np.array([_line(data["lockup"]["engage"], g, f"{where}.lockup.engage", n) for g in gears])
        rel = np.array([_line(data["lockup"]["release"], g, f"{where}.lockup.release", n) for g in gears])
        for g in range(N_GEARS - 1):
            if np.any(down[g] >= up[g]):
                raise ConfigError(f"{where}: downshift line {down_keys[g]!r} must lie below upshift line "
                                  f"{up_keys[g]!r} at every throttle point (hysteresis)")
            if np.any(np.diff(up[:, 0]) < 0) and g == 0:
                raise ConfigError(f"{where}: upshift lines must not decrease from gear to gear")
        if np.any(rel > eng):
            raise ConfigError(f"{where}: lock-up release speeds must not exceed the engage speeds")
        if not 0.0 <= throttle <= 1.0:
            raise ValueError(f"throttle = {throttle} is out of range: allowed 0..1")
        self.map_name = str(data.get("name", p.stem))
        self.path = p
        self.throttle = throttle

        def at(lines: np.ndarray) -> np.ndarray:
            return np.array([np.interp(throttle, t, line) for line in lines])

        self.up_kmh, self.down_kmh = at(up), at(down)
        self.engage_kmh, self.release_kmh = at(eng), at(rel)

    def act(self, readout: Readout) -> np.ndarray:
        n = readout.speed.size
        v = readout.speed_kmh
        gear = readout.target_gear.astype(int)
        idle = ~readout.shifting
        up = idle & (gear < N_GEARS) & (v >= self.up_kmh[np.clip(gear - 1, 0, N_GEARS - 2)])
        down = idle & (gear > 1) & (v < self.down_kmh[np.clip(gear - 2, 0, N_GEARS - 2)]) & ~up
        new = gear + up - down
        g0 = np.clip(new - 1, 0, N_GEARS - 1)
        on = readout.lockup_command == 1
        lock = np.where(on, v >= self.release_kmh[g0], v >= self.engage_kmh[g0])
        return np.column_stack([new.astype(float), lock.astype(float), np.full(n, self.throttle)])
