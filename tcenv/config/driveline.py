"""Configuration of the driveline: engine, converter, gearbox, vehicle, soils.

Frozen dataclasses validated on construction; units are in the field names (rpm, kW, N*m, kg...),
converted to SI when ``DrivelineConfig.build()`` makes the physics objects.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from tcenv import units
from tcenv.config.fields import (
    Config,
    ConfigError,
    choice,
    number,
    numbers,
    pairs,
    reject_unknown,
    sub_config,
    text,
)
from tcenv.paths import DATA_DIR
from tcenv.physics.converter import (
    CAPACITY_CONVENTIONS,
    Converter,
    CubicConverter,
    QuadraticConverter,
    TabulatedConverter,
    read_csv_table,
)
from tcenv.physics.driveline import Driveline, Soil, VehicleBody
from tcenv.physics.engine import LEIDERMAN_COEFFICIENTS, DieselEngine, friction_torque_at
from tcenv.physics.gearbox import N_GEARS, Gearbox


def resolve_data_file(name: str, base: Path | None = None) -> Path:
    """Find a data file: as given (absolute), next to ``base`` (the preset file), or in ``tcenv/data``."""
    p = Path(name)
    candidates = [p] if p.is_absolute() else ([base / p] if base else []) + [DATA_DIR / p, Path.cwd() / p]
    for c in candidates:
        if c.is_file():
            return c
    raise ConfigError(f"data file {name!r} not found (looked in: {', '.join(str(c) for c in candidates)})")


@dataclasses.dataclass(frozen=True)
class EngineConfig(Config):
    """Diesel engine. ``model = "leiderman"`` needs power, rated and high-idle speed; ``"table"`` reads a map."""

    section: ClassVar[str] = "engine"
    model: str = choice("leiderman", ("leiderman", "table"), doc="full-load curve source")
    max_power_kw: float | None = number(None, lo=1.0, hi=5000.0, unit="kW", optional=True,
                                        doc="rated (maximum) power, Leiderman model")
    rated_speed_rpm: float | None = number(None, lo=500.0, hi=6000.0, unit="rpm", optional=True,
                                           doc="speed of rated power, Leiderman model")
    high_idle_rpm: float | None = number(None, lo=500.0, hi=7000.0, unit="rpm", optional=True,
                                         doc="governed no-load speed at full throttle, Leiderman model")
    leiderman_coefficients: str = choice("di-diesel", (*sorted(LEIDERMAN_COEFFICIENTS), "custom"))
    leiderman_abc: tuple[float, float, float] | None = numbers(None, lo=0.0, hi=5.0, lo_open=True, min_len=3,
                                                               max_len=3, optional=True,
                                                               doc="(a, b, c) when coefficients = custom")
    table: str | None = text(None, doc="CSV with engine_speed_rpm, torque_nm (fuelled map), loss_nm")
    table_interpolation: str = choice("linear", ("linear", "pchip"))
    table_torque: str = choice("fuelled", ("fuelled", "net"),
                               doc="what the table's torque_nm is: the fuelled map before friction (Chrono's), "
                                   "or the net torque at the crankshaft, friction already off (a catalogue's)")
    idle_rpm: float = number(700.0, lo=200.0, hi=2000.0, unit="rpm")
    idle_governor_band_rpm: float = number(100.0, lo=1.0, hi=1000.0, unit="rpm")
    stall_speed_rpm: float = number(450.0, lo=50.0, hi=1500.0, unit="rpm", doc="the engine dies below")
    friction_speed_rpm: tuple[float, ...] | None = numbers(None, lo=0.0, hi=10000.0, min_len=2, unit="rpm",
                                                           optional=True)
    friction_torque_nm: tuple[float, ...] | None = numbers(None, lo=0.0, hi=5000.0, min_len=2, unit="N*m",
                                                           optional=True)
    inertia_kgm2: float = number(2.0, lo=0.01, hi=100.0, unit="kg*m^2", doc="crankshaft + flywheel")
    indicated_efficiency: float = number(0.44, lo=0.05, hi=0.7, unit="-")
    fuel_lhv_mj_per_kg: float = number(42.7, lo=10.0, hi=60.0, unit="MJ/kg")

    def check(self) -> None:
        leid = ("max_power_kw", "rated_speed_rpm", "high_idle_rpm")
        if self.model == "leiderman":
            for k in leid:
                if getattr(self, k) is None:
                    raise ConfigError(f"{self.key(k)} is required for engine.model = 'leiderman'")
            assert self.rated_speed_rpm is not None and self.high_idle_rpm is not None
            if self.high_idle_rpm <= self.rated_speed_rpm:
                raise ConfigError(f"{self.key('high_idle_rpm')} = {self.high_idle_rpm} is out of range: "
                                  f"allowed > rated_speed_rpm = {self.rated_speed_rpm}")
            if self.table is not None:
                raise ConfigError(f"{self.key('table')} is only allowed with engine.model = 'table'")
            if self.friction_speed_rpm is None or self.friction_torque_nm is None:
                raise ConfigError(f"{self.key('friction_speed_rpm')} and friction_torque_nm are required "
                                  "for engine.model = 'leiderman'")
            if self.table_torque != "fuelled":
                raise ConfigError(f"{self.key('table_torque')} is only allowed with engine.model = 'table'")
        else:
            if self.table is None:
                raise ConfigError(f"{self.key('table')} is required for engine.model = 'table'")
            for k in leid:
                if getattr(self, k) is not None:
                    raise ConfigError(f"{self.key(k)} is not allowed with engine.model = 'table' "
                                      "(the table gives the curve)")
        if (self.leiderman_coefficients == "custom") != (self.leiderman_abc is not None):
            raise ConfigError(f"{self.key('leiderman_abc')} must be given exactly when "
                              "leiderman_coefficients = 'custom'")
        if (self.friction_speed_rpm is None) != (self.friction_torque_nm is None):
            raise ConfigError(f"{self.key('friction_speed_rpm')} and friction_torque_nm go together")
        if self.friction_speed_rpm is not None and self.friction_torque_nm is not None:
            if len(self.friction_speed_rpm) != len(self.friction_torque_nm):
                raise ConfigError(f"{self.key('friction_torque_nm')} needs one value per friction_speed_rpm")
        if not self.stall_speed_rpm < self.idle_rpm:
            raise ConfigError(f"{self.key('stall_speed_rpm')} = {self.stall_speed_rpm} is out of range: "
                              f"allowed < idle_rpm = {self.idle_rpm}")

    def build(self, base: Path | None = None) -> DieselEngine:
        common: dict[str, Any] = {
            "omega_idle": float(units.rpm_to_rad_s(self.idle_rpm)),
            "idle_band": float(units.rpm_to_rad_s(self.idle_governor_band_rpm)),
            "omega_stall": float(units.rpm_to_rad_s(self.stall_speed_rpm)),
            "inertia": self.inertia_kgm2,
            "eta_indicated": self.indicated_efficiency,
            "lhv": self.fuel_lhv_mj_per_kg * 1e6,
        }
        if self.model == "leiderman":
            assert self.max_power_kw and self.rated_speed_rpm and self.high_idle_rpm
            assert self.friction_speed_rpm is not None and self.friction_torque_nm is not None
            coeff: Any = self.leiderman_abc if self.leiderman_coefficients == "custom" else \
                self.leiderman_coefficients
            try:
                return DieselEngine.leiderman(
                    self.max_power_kw * 1e3,
                    float(units.rpm_to_rad_s(self.rated_speed_rpm)),
                    float(units.rpm_to_rad_s(self.high_idle_rpm)),
                    coeff,
                    friction_speed=units.rpm_to_rad_s(self.friction_speed_rpm),
                    friction_torque=self.friction_torque_nm,
                    name="engine",
                    **common,
                )
            except ValueError as exc:
                raise ConfigError(f"engine: {exc}") from None
        assert self.table is not None
        speed_rpm, torque, loss = read_engine_csv(resolve_data_file(self.table, base))
        if self.friction_speed_rpm is not None:
            fr_rpm, fr_nm = np.asarray(self.friction_speed_rpm), np.asarray(self.friction_torque_nm)
        elif loss is not None:
            fr_rpm, fr_nm = loss
        else:
            raise ConfigError(f"{self.key('friction_speed_rpm')} is required: the table has no loss_nm column")
        if self.table_torque == "net":  # the fuelled map is the net torque with the friction added back
            torque = torque + friction_torque_at(units.rpm_to_rad_s(np.asarray(fr_rpm, dtype=float)),
                                                 np.asarray(fr_nm, dtype=float), units.rpm_to_rad_s(speed_rpm))
        try:
            return DieselEngine.from_table(
                units.rpm_to_rad_s(speed_rpm), torque, self.table_interpolation,
                friction_speed=units.rpm_to_rad_s(fr_rpm), friction_torque=fr_nm,
                name=Path(self.table).stem, **common,
            )
        except ValueError as exc:
            raise ConfigError(f"engine: {exc}") from None


def read_engine_csv(path: Path) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
    """Read an engine map CSV: ``engine_speed_rpm, torque_nm[, loss_nm]``; empty cells are skipped.

    Returns (speed_rpm, fuelled torque N*m, (loss speeds rpm, friction magnitudes N*m) or None);
    the loss column's negative values (friction) become positive magnitudes.
    """
    header, rows = read_csv_table(path)
    for col in ("engine_speed_rpm", "torque_nm"):
        if col not in header:
            raise ConfigError(f"{path}: no {col!r} column (columns: {header})")
    n = rows[:, header.index("engine_speed_rpm")]
    t = rows[:, header.index("torque_nm")]
    ok = np.isfinite(t)
    loss = None
    if "loss_nm" in header:
        lcol = rows[:, header.index("loss_nm")]
        lk = np.isfinite(lcol)
        loss = (n[lk], -lcol[lk])
    return n[ok], t[ok], loss


@dataclasses.dataclass(frozen=True)
class ConverterConfig(Config):
    """Torque converter: one of the paper's models or a table, plus the rotating inertias."""

    section: ClassVar[str] = "converter"
    model: str = choice("cubic", ("quadratic", "cubic", "table"))
    eta1: float | None = number(None, lo=0.0, hi=1.0, lo_open=True, hi_open=True, optional=True,
                                doc="peak efficiency (models)")
    i1: float | None = number(None, lo=0.0, hi=1.0, lo_open=True, hi_open=True, optional=True,
                              doc="speed ratio of the peak (models)")
    kh0: float | None = number(None, lo=1.0, hi=10.0, lo_open=True, optional=True,
                               doc="stall torque ratio (cubic)")
    k0: float | None = number(None, lo=0.0, hi=1e6, lo_open=True, unit="(rad/s)^2/(N*m)", optional=True,
                              doc="stall absorption coefficient (models)")
    absorption: str = choice("paper", ("paper", "paper_normalised"))
    c_cpl: float = number(0.95, lo=0.5, hi=1.0, lo_open=True)
    table: str | None = text(None, doc="CSV of the converter characteristic (table model)")
    convention: str | None = text(None, doc=f"capacity convention, one of {CAPACITY_CONVENTIONS}")
    torque_ratio_points: tuple[tuple[float, float], ...] | None = pairs(
        None, doc="[[i, Kh], ...] when the table has no torque_ratio column")
    torque_ratio_interpolation: str = choice("pchip", ("pchip", "linear"))
    absorption_interpolation: str = choice("pchip", ("pchip", "linear"))
    lambda_diameter_m: float | None = number(None, lo=0.05, hi=2.0, unit="m", optional=True)
    lambda_density_kg_m3: float | None = number(None, lo=500.0, hi=1500.0, unit="kg/m^3", optional=True)
    lambda_gravity_m_s2: float | None = number(None, lo=9.0, hi=10.0, unit="m/s^2", optional=True)
    k_scale: float = number(1.0, lo=0.01, hi=100.0, doc="multiplies the table's K (size scaling)")
    impeller_inertia_kgm2: float = number(0.5, lo=0.0, hi=50.0, unit="kg*m^2")
    turbine_inertia_kgm2: float = number(0.3, lo=0.001, hi=50.0, unit="kg*m^2",
                                         doc="turbine + gearbox input shaft")

    def check(self) -> None:
        needed = {"quadratic": ("eta1", "i1", "k0"), "cubic": ("eta1", "i1", "kh0", "k0"), "table": ("table",)}
        for k in needed[self.model]:
            if getattr(self, k) is None:
                raise ConfigError(f"{self.key(k)} is required for converter.model = {self.model!r}")
        model_keys = ("eta1", "i1", "kh0", "k0")
        table_keys = ("table", "convention", "torque_ratio_points", "lambda_diameter_m", "lambda_density_kg_m3",
                      "lambda_gravity_m_s2")
        forbidden: tuple[str, ...] = table_keys if self.model != "table" else model_keys
        if self.model == "quadratic":
            forbidden = (*forbidden, "kh0")
        for k in forbidden:
            if getattr(self, k) is not None:
                raise ConfigError(f"{self.key(k)} is not allowed with converter.model = {self.model!r}")
        if self.convention is not None and self.convention not in CAPACITY_CONVENTIONS:
            raise ConfigError(f"{self.key('convention')} = {self.convention!r} is not allowed: "
                              f"allowed one of {list(CAPACITY_CONVENTIONS)}")

    def build(self, base: Path | None = None) -> Converter:
        try:
            if self.model == "quadratic":
                assert self.eta1 is not None and self.i1 is not None and self.k0 is not None
                return QuadraticConverter(self.eta1, self.i1, self.k0, self.absorption, self.c_cpl)
            if self.model == "cubic":
                assert self.eta1 is not None and self.i1 is not None and self.kh0 is not None
                assert self.k0 is not None
                return CubicConverter(self.eta1, self.i1, self.kh0, self.k0, self.absorption, self.c_cpl)
            assert self.table is not None
            tab = TabulatedConverter.from_csv(
                resolve_data_file(self.table, base), convention=self.convention,
                torque_ratio_points=self.torque_ratio_points,
                torque_ratio_interpolation=self.torque_ratio_interpolation,
                absorption_interpolation=self.absorption_interpolation,
                diameter_m=self.lambda_diameter_m, density_kg_m3=self.lambda_density_kg_m3,
                gravity_m_s2=self.lambda_gravity_m_s2,
            )
            return tab if self.k_scale == 1.0 else tab.scaled(self.k_scale, tab.name)
        except ConfigError:
            raise
        except ValueError as exc:
            raise ConfigError(f"converter: {exc}") from None


@dataclasses.dataclass(frozen=True)
class GearboxConfig(Config):
    """Powershift gearbox and final drive (ratios input/output speed)."""

    section: ClassVar[str] = "gearbox"
    ratios: tuple[float, ...] = numbers((3.49, 1.86, 1.41, 1.00, 0.75, 0.65), lo=0.1, hi=20.0,
                                        min_len=N_GEARS, max_len=N_GEARS,
                                        doc=f"forward ratios, 1st first ({N_GEARS} gears)")
    efficiencies: tuple[float, ...] = numbers((0.97,) * N_GEARS, lo=0.5, hi=1.0, min_len=N_GEARS, max_len=N_GEARS)
    final_drive: float = number(7.2, lo=0.5, hi=40.0)
    final_drive_efficiency: float = number(0.95, lo=0.5, hi=1.0)

    def check(self) -> None:
        if any(b >= a for a, b in zip(self.ratios, self.ratios[1:], strict=False)):
            raise ConfigError(f"{self.key('ratios')} = {list(self.ratios)} is out of range: "
                              "allowed strictly decreasing (1st gear first)")

    def build(self) -> Gearbox:
        return Gearbox(self.ratios, self.efficiencies, self.final_drive, self.final_drive_efficiency)


@dataclasses.dataclass(frozen=True)
class VehicleConfig(Config):
    """Vehicle body: mass, wheels, aerodynamics."""

    section: ClassVar[str] = "vehicle"
    mass_kg: float = number(14000.0, lo=500.0, hi=200000.0, unit="kg", doc="kerb mass")
    payload_kg: float = number(0.0, lo=0.0, hi=100000.0, unit="kg")
    wheel_radius_m: float = number(0.55, lo=0.2, hi=2.0, unit="m", doc="dynamic rolling radius")
    wheel_inertia_kgm2: float = number(150.0, lo=0.0, hi=5000.0, unit="kg*m^2", doc="all wheels")
    drag_area_m2: float = number(5.0, lo=0.0, hi=50.0, unit="m^2", doc="Cd*A")
    air_density_kg_m3: float = number(1.2, lo=0.5, hi=1.5, unit="kg/m^3")
    gravity_m_s2: float = number(9.81, lo=9.7, hi=9.9, unit="m/s^2")

    def build(self) -> VehicleBody:
        return VehicleBody(self.mass_kg + self.payload_kg, self.wheel_radius_m, self.wheel_inertia_kgm2,
                           self.drag_area_m2, self.air_density_kg_m3, self.gravity_m_s2)


@dataclasses.dataclass(frozen=True)
class SoilConfig(Config):
    """A ground type."""

    section: ClassVar[str] = "soils"
    rolling_coefficient: float = number(0.015, lo=0.0, hi=0.5)
    adhesion: float = number(0.8, lo=0.0, hi=1.5)


@dataclasses.dataclass(frozen=True)
class ClutchConfig(Config):
    """Lock-up and shift clutches: capacities and the engagement/release times of their ramps."""

    section: ClassVar[str] = "clutches"
    lockup_capacity_nm: float = number(2000.0, lo=10.0, hi=50000.0, unit="N*m",
                                       doc="torque the fully engaged lock-up clutch transmits slipping")
    lockup_engage_s: float = number(0.3, lo=0.01, hi=5.0, unit="s", doc="capacity ramp 0 -> full")
    lockup_release_s: float = number(0.1, lo=0.01, hi=5.0, unit="s", doc="capacity ramp full -> 0")
    shift_capacity_nm: float = number(4000.0, lo=10.0, hi=100000.0, unit="N*m",
                                      doc="gear clutch capacity at the gearbox input")
    shift_ramp_s: float = number(0.3, lo=0.01, hi=5.0, unit="s",
                                 doc="oncoming clutch fills and offgoing clutch releases over this time")
    max_engine_speed_rpm: float = number(2800.0, lo=500.0, hi=10000.0, unit="rpm",
                                         doc="downshifts that would drive the input above this are rejected")
    min_engine_speed_rpm: float = number(1000.0, lo=100.0, hi=5000.0, unit="rpm",
                                         doc="with the TCU protections on: no lock-up while the turbine turns "
                                             "slower, no upshift to a gear whose input would turn slower")


def _default_soils() -> dict[str, SoilConfig]:
    return {"road": SoilConfig(0.015, 0.8), "soft": SoilConfig(0.1, 0.45)}


@dataclasses.dataclass(frozen=True)
class DrivelineConfig(Config):
    """The whole vehicle: ``engine``, ``converter``, ``gearbox``, ``vehicle``, ``clutches``, ``soils`` sections."""

    section: ClassVar[str] = ""
    name: str = text("custom", optional=False)
    description: str = text("", optional=False)
    engine: EngineConfig = sub_config(EngineConfig, lambda: EngineConfig(
        max_power_kw=195.0, rated_speed_rpm=2300.0, high_idle_rpm=2530.0,
        friction_speed_rpm=(0.0, 700.0, 1500.0, 2300.0, 2800.0), friction_torque_nm=(0.0, 35.0, 50.0, 70.0, 85.0)))
    converter: ConverterConfig = sub_config(ConverterConfig, lambda: ConverterConfig(
        eta1=0.86, i1=0.83, kh0=2.5, k0=41.0))
    gearbox: GearboxConfig = sub_config(GearboxConfig)
    vehicle: VehicleConfig = sub_config(VehicleConfig)
    clutches: ClutchConfig = sub_config(ClutchConfig)
    soils: Any = dataclasses.field(default_factory=_default_soils)
    #: directory of the preset file, for relative data paths (not part of the configuration)
    base_dir: str | None = dataclasses.field(default=None, compare=False)

    def __post_init__(self) -> None:
        soils = self.soils
        if not isinstance(soils, dict) or not soils:
            raise ConfigError("soils must be a non-empty table of named soils")
        object.__setattr__(self, "soils", {str(k): SoilConfig.from_mapping(v, f"soils.{k}")
                                           for k, v in soils.items()})
        super().__post_init__()
        lo, hi = self.engine.stall_speed_rpm, self.clutches.max_engine_speed_rpm
        if not lo < self.clutches.min_engine_speed_rpm < hi:
            raise ConfigError(f"clutches.min_engine_speed_rpm = {self.clutches.min_engine_speed_rpm} is out of range: "
                              f"allowed between engine.stall_speed_rpm ({lo}) and clutches.max_engine_speed_rpm ({hi})")

    @classmethod
    def from_mapping(cls, mapping: Any, prefix: str | None = None) -> DrivelineConfig:  # type: ignore[override]
        if isinstance(mapping, DrivelineConfig):
            return mapping
        if not isinstance(mapping, dict):
            raise ConfigError(f"a driveline configuration must be a mapping, got {mapping!r}")
        allowed = [n for n in cls.field_names() if n != "base_dir"]
        reject_unknown(mapping, allowed, "")
        kwargs: dict[str, Any] = {}
        for sec, sub in (("engine", EngineConfig), ("converter", ConverterConfig), ("gearbox", GearboxConfig),
                         ("vehicle", VehicleConfig), ("clutches", ClutchConfig)):
            if sec in mapping:
                kwargs[sec] = sub.from_mapping(mapping[sec])
        for k in ("name", "description", "soils"):
            if k in mapping:
                kwargs[k] = mapping[k]
        return cls(**kwargs)

    def to_mapping(self) -> dict[str, Any]:
        out = super().to_mapping()
        out.pop("base_dir", None)
        out["soils"] = {k: v.to_mapping() for k, v in self.soils.items()}
        return out

    def build(self) -> Driveline:
        """The physics objects (SI) for this configuration."""
        base = Path(self.base_dir) if self.base_dir else None
        return Driveline(
            engine=self.engine.build(base),
            converter=self.converter.build(base),
            gearbox=self.gearbox.build(),
            body=self.vehicle.build(),
            impeller_inertia=self.converter.impeller_inertia_kgm2,
            input_inertia=self.converter.turbine_inertia_kgm2,
            soils={k: Soil(k, v.rolling_coefficient, v.adhesion) for k, v in self.soils.items()},
        )
