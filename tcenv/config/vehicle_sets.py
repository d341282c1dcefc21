"""Vehicle ranges and named, versioned vehicle sets (``tcenv/vehicle_sets/*.toml``).

A vehicle set draws ``count`` vehicles around a centre preset from ``VehicleRanges`` with its own seed
(``tcenv.analysis.vehicle_draw``), as a suite names scenarios: the training set ``train``, the
interpolation set (the same ranges, another seed) and the extrapolation set (wider ranges, every vehicle
outside the training box in at least one factor), after Kirk et al.'s protocol of train/test contexts
that CARL follows. The presets themselves are the real held-out vehicles; none is drawn from, except as
a range's centre.

A set's TOML file::

    name = "interpolation"
    version = "1"
    description = "..."
    count = 16
    seed = 1
    ranges_from = "train"      # or a [ranges] table of its own
    outside_of = "train"       # optional: reject draws inside that set's ranges

A union of sets has ``name``, ``version``, ``description`` and ``parts = ["train", "train-wide"]`` only: its
members are the parts' members in order (each part drawn from its own seed), so a training set can weight
one class of vehicles by holding it twice, once on its own and once inside a wider set.

Ranges are scale factors of the centre's values (``*_scale``: 1 is the centre) or absolute values in the
unit the key names; each is ``[low, high]``, drawn uniformly, or log-uniformly where ``log_uniform`` names
it (a mass range of 10-130 t would otherwise hold few vehicles below 40 t). ``final_drive_load_exponent``,
optional, makes the final drive follow the load: the drawn final drive is multiplied by ``(mass_scale /
torque_scale) ** exponent`` (1 keeps the centre's tractive force per weight: a heavier vehicle on the same
engine gets a lower gearing, as a hauler has).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, ClassVar

from tcenv.config.fields import Config, ConfigError, integer, numbers, reject_unknown, text
from tcenv.config.presets import read_toml, shipped_names, shipped_toml
from tcenv.paths import PACKAGE_DIR
from tcenv.physics.engine import LEIDERMAN_COEFFICIENTS

VEHICLE_SETS_DIR = PACKAGE_DIR / "vehicle_sets"


def _pair(default: tuple[float, float], lo: float, hi: float, unit: str = "", doc: str = "",
          lo_open: bool = False, hi_open: bool = False) -> Any:
    return numbers(default, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, min_len=2, max_len=2, unit=unit,
                   doc=doc)


@dataclasses.dataclass(frozen=True)
class VehicleRanges(Config):
    """Where a drawn vehicle's values lie, around a centre preset (``[low, high]`` each, uniform).

    The defaults are the ``train`` set's (its TOML file states them again, with the reasons).
    Derived from the draw, not drawn: the converter's ``K0`` (from the drawn stall speed,
    ``tcenv.analysis.matching.k0_for_stall_speed``), the clutch capacities and the engine's friction
    (scaled with the peak torque, power / rated speed), the engine's inertia (with the power), the
    wheels' inertia (with mass * radius^2), the high idle and the over-speed limit (with the rated speed).
    """

    section: ClassVar[str] = "ranges"
    mass_scale: tuple[float, float] = _pair((0.7, 1.4), 0.2, 20.0, doc="kerb mass / the centre's")
    power_scale: tuple[float, float] = _pair((0.75, 1.35), 0.2, 10.0, doc="rated power / the centre's")
    rated_speed_scale: tuple[float, float] = _pair((0.9, 1.1), 0.5, 2.0, doc="rated speed / the centre's")
    #: the shapes of the full-load curve drawn from (sets of Leiderman's coefficients)
    torque_curves: tuple[str, ...] = ("di-diesel", "di-diesel-classic", "prechamber-diesel")
    converter_eta1: tuple[float, float] = _pair((0.84, 0.88), 0.0, 1.0, lo_open=True, hi_open=True,
                                                doc="peak efficiency (the paper's typical range)")
    converter_i1: tuple[float, float] = _pair((0.80, 0.86), 0.0, 1.0, lo_open=True, hi_open=True,
                                              doc="speed ratio of the peak (the paper's typical range)")
    converter_kh0: tuple[float, float] = _pair((2.0, 2.8), 1.0, 10.0, lo_open=True, doc="stall torque ratio")
    stall_speed_fraction: tuple[float, float] = _pair((0.7, 0.9), 0.3, 1.2,
                                                      doc="full-throttle converter stall speed / rated speed")
    ratio_spread_scale: tuple[float, float] = _pair((0.8, 1.25), 0.3, 3.0,
                                                    doc="exponent on the ratios relative to top gear: "
                                                        "spread (1st / 6th) ** scale")
    final_drive_scale: tuple[float, float] = _pair((0.85, 1.2), 0.2, 10.0,
                                                   doc="final drive / the centre's (before the load's factor)")
    wheel_radius_scale: tuple[float, float] = _pair((0.9, 1.1), 0.3, 3.0, doc="tyre radius / the centre's")
    shift_ramp_s: tuple[float, float] = _pair((0.2, 0.45), 0.01, 5.0, unit="s", doc="clutch-to-clutch ramp")
    lockup_engage_s: tuple[float, float] = _pair((0.2, 0.5), 0.01, 5.0, unit="s", doc="lock-up engagement")
    #: optional (None: the final drive is the centre's times ``final_drive_scale`` alone); drawn after the others
    final_drive_load_exponent: tuple[float, float] | None = numbers(
        None, lo=0.0, hi=2.0, min_len=2, max_len=2, optional=True,
        doc="the final drive also times (mass_scale / torque_scale) ** exponent")
    #: the ranges drawn log-uniformly (their lows above 0), the others uniformly
    log_uniform: tuple[str, ...] = ()

    @classmethod
    def range_names(cls) -> list[str]:
        """The numeric ``[low, high]`` fields, in order (the optional ones included)."""
        return [f.name for f in dataclasses.fields(cls) if f.name not in ("torque_curves", "log_uniform")]

    @classmethod
    def optional_names(cls) -> list[str]:
        """The ranges a set may leave out (default None); drawn after the others and the torque curve."""
        return [f.name for f in dataclasses.fields(cls) if f.name in cls.range_names() and f.default is None]

    def drawn_names(self) -> list[str]:
        """The ranges this instance draws: ``range_names()`` without the optional ones left at None."""
        return [name for name in self.range_names() if getattr(self, name) is not None]

    def check(self) -> None:
        for name in self.drawn_names():
            lo, hi = getattr(self, name)
            if lo > hi:
                raise ConfigError(f"{self.key(name)} = [{lo}, {hi}] is out of range: allowed low <= high")
        logs = self.log_uniform
        if isinstance(logs, str) or not all(n in self.drawn_names() for n in logs):
            raise ConfigError(f"{self.key('log_uniform')} = {logs!r} is not allowed: allowed a list of "
                              f"{self.drawn_names()}")
        for name in logs:
            if getattr(self, name)[0] <= 0.0:
                raise ConfigError(f"{self.key(name)} = {list(getattr(self, name))} is out of range for a "
                                  f"log-uniform draw ({self.key('log_uniform')}): allowed 0 < low")
        object.__setattr__(self, "log_uniform", tuple(logs))
        curves = self.torque_curves
        if isinstance(curves, str) or not curves or not all(c in LEIDERMAN_COEFFICIENTS for c in curves):
            raise ConfigError(f"{self.key('torque_curves')} = {curves!r} is not allowed: allowed a non-empty "
                              f"list of {sorted(LEIDERMAN_COEFFICIENTS)}")
        object.__setattr__(self, "torque_curves", tuple(curves))

    def contains(self, factors: dict[str, Any]) -> bool:
        """Whether every drawn factor (``tcenv.analysis.vehicle_draw.VehicleDraw.factors``) lies in these ranges."""
        for name in self.drawn_names():
            lo, hi = getattr(self, name)
            # an optional range a draw did not have counts as 0 (no load-following exponent: 0)
            if not lo <= factors.get(name, 0.0) <= hi:
                return False
        return factors["torque_curve"] in self.torque_curves

    def to_mapping(self) -> dict[str, Any]:
        out = super().to_mapping()
        out["torque_curves"] = list(self.torque_curves)
        out["log_uniform"] = list(self.log_uniform)
        return out


@dataclasses.dataclass(frozen=True)
class VehicleSet:
    """``count`` vehicles drawn from ``ranges`` with ``seed``; ``outside``: a box no member lies inside.

    A union (``parts``): the parts' members in order; its ``ranges`` is None and ``count`` their sum.
    """

    name: str
    version: str
    description: str
    count: int
    seed: int
    ranges: VehicleRanges | None
    outside: VehicleRanges | None = None
    parts: tuple[VehicleSet, ...] = ()

    @property
    def key(self) -> str:
        """What names the set's members everywhere (caches, model metadata): ``name@version``."""
        return f"{self.name}@{self.version}"


@dataclasses.dataclass(frozen=True)
class _SetFile(Config):
    section: ClassVar[str] = ""
    name: str = text("", optional=False)
    version: str = text("", optional=False)
    description: str = text("", optional=False)
    count: int = integer(1, lo=1, hi=100000, doc="vehicles in the set")
    seed: int = integer(0, lo=0, hi=2**32 - 1)


def available_vehicle_sets() -> list[str]:
    """Names of the shipped vehicle sets, sorted."""
    return shipped_names(VEHICLE_SETS_DIR)


def _set_path(name_or_path: str | Path) -> Path:
    return shipped_toml(name_or_path, VEHICLE_SETS_DIR, "vehicle set")


def _ranges_of(name: str, where: str) -> VehicleRanges:
    data = read_toml(_set_path(name))
    if "ranges" not in data:
        raise ConfigError(f"{where}: vehicle set {name!r} has no [ranges] table of its own to refer to")
    return VehicleRanges.from_mapping(data["ranges"])


def load_vehicle_set(name_or_path: str | Path) -> VehicleSet:
    """A shipped vehicle set by name (``available_vehicle_sets()``: ``train``, ``train-wide``, ...) or a TOML path."""
    path = _set_path(name_or_path)
    data = read_toml(path)
    if "parts" in data:
        return _load_union(path, data)
    head = {k: v for k, v in data.items() if k in ("name", "version", "description", "count", "seed")}
    try:
        reject_unknown(data, ["name", "version", "description", "count", "seed", "ranges", "ranges_from",
                              "outside_of"], "")
        for key in ("name", "version", "count", "seed"):
            if key not in data:
                raise ConfigError(f"a vehicle set needs '{key}'")
        meta = _SetFile.from_mapping(head)
        if ("ranges" in data) == ("ranges_from" in data):
            raise ConfigError("a vehicle set needs exactly one of [ranges] and ranges_from")
        ranges = (VehicleRanges.from_mapping(data["ranges"]) if "ranges" in data
                  else _ranges_of(str(data["ranges_from"]), "ranges_from"))
        outside = _ranges_of(str(data["outside_of"]), "outside_of") if "outside_of" in data else None
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return VehicleSet(meta.name, meta.version, meta.description, meta.count, meta.seed, ranges, outside)


def _load_union(path: Path, data: dict[str, Any]) -> VehicleSet:
    try:
        reject_unknown(data, ["name", "version", "description", "parts"], "")
        for key in ("name", "version"):
            if key not in data:
                raise ConfigError(f"a vehicle set needs '{key}'")
        names = data["parts"]
        if isinstance(names, str) or not isinstance(names, list) or not names:
            raise ConfigError(f"parts = {names!r} is not allowed: allowed a non-empty list of vehicle sets")
        parts = tuple(load_vehicle_set(str(n)) for n in names)
        if any(part.parts for part in parts):
            raise ConfigError(f"parts = {names!r}: a part is a union itself; allowed sets with ranges")
        meta = _SetFile.from_mapping({k: v for k, v in data.items() if k in ("name", "version", "description")}
                                     | {"count": sum(part.count for part in parts)})
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return VehicleSet(meta.name, meta.version, meta.description, meta.count, 0, None, None, parts)
