"""Validated configuration (frozen dataclasses) and TOML presets."""

from tcenv.config.driveline import (
    ClutchConfig,
    ConverterConfig,
    DrivelineConfig,
    EngineConfig,
    GearboxConfig,
    SoilConfig,
    VehicleConfig,
)
from tcenv.config.fields import ConfigError
from tcenv.config.presets import available_presets, load_preset, load_preset_with_provenance

__all__ = [
    "ClutchConfig",
    "ConfigError",
    "ConverterConfig",
    "DrivelineConfig",
    "EngineConfig",
    "GearboxConfig",
    "SoilConfig",
    "VehicleConfig",
    "available_presets",
    "load_preset",
    "load_preset_with_provenance",
]
