"""Presets: TOML files describing a whole vehicle, each value marked with its provenance.

A preset file holds the sections of ``DrivelineConfig`` plus a ``[provenance]`` table mapping every
dotted key that the file sets (``"engine.max_power_kw"``) to a string that starts with ``paper:``,
``data:``, ``derived:`` or ``assumption:``, followed by a reason. Loading checks that every value is
marked and that no mark names a key the file does not set.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from tcenv.config.driveline import DrivelineConfig
from tcenv.config.fields import ConfigError
from tcenv.paths import PRESETS_DIR

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

PROVENANCE_KINDS = ("paper", "data", "derived", "assumption")


def available_presets() -> list[str]:
    """Names of the shipped presets."""
    return shipped_names(PRESETS_DIR)


def shipped_names(directory: Path) -> list[str]:
    """The names of the TOML files shipped in ``directory`` (presets, suites, vehicle sets), sorted."""
    return sorted(p.stem for p in directory.glob("*.toml"))


def shipped_toml(name_or_path: str | Path, directory: Path, what: str) -> Path:
    """The TOML file of a name shipped in ``directory``, or the given path to a TOML file.

    ``what`` names the kind in the error (``"preset"``, ``"suite"``, ``"vehicle set"``).
    """
    p = Path(name_or_path)
    if p.suffix == ".toml" and p.is_file():
        return p
    shipped = directory / f"{name_or_path}.toml"
    if shipped.is_file():
        return shipped
    raise ConfigError(f"{what} {str(name_or_path)!r} not found: allowed one of {shipped_names(directory)} "
                      "or a .toml path")


def preset_path(name_or_path: str | Path) -> Path:
    """The file of a shipped preset name, or the given path to a TOML file."""
    return shipped_toml(name_or_path, PRESETS_DIR, "preset")


def read_toml(path: Path) -> dict[str, Any]:
    """The parsed TOML file ``path``; malformed TOML raises ``ConfigError``."""
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: malformed TOML: {exc}") from None


def _leaves(mapping: Mapping[str, Any], prefix: str = "") -> list[str]:
    out = []
    for k, v in mapping.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, Mapping):
            out.extend(_leaves(v, key))
        else:
            out.append(key)
    return out


def check_provenance(data: Mapping[str, Any], provenance: Mapping[str, Any], where: str) -> None:
    """Every leaf key of ``data`` has a provenance string of a known kind, and nothing else has one."""
    leaves = set(_leaves(data))
    for key in sorted(leaves):
        mark = provenance.get(key)
        if mark is None:
            raise ConfigError(f"{where}: value {key!r} has no [provenance] entry (mark it paper:, data:, "
                              "derived: or assumption: with a reason)")
        kind, _, reason = str(mark).partition(":")
        if kind.strip() not in PROVENANCE_KINDS or not reason.strip():
            raise ConfigError(f"{where}: provenance of {key!r} must read '<kind>: <reason>' with kind one of "
                              f"{list(PROVENANCE_KINDS)}, got {mark!r}")
    extra = sorted(set(provenance) - leaves)
    if extra:
        raise ConfigError(f"{where}: [provenance] names keys the preset does not set: {extra}")


def load_preset_with_provenance(name_or_path: str | Path) -> tuple[DrivelineConfig, dict[str, str]]:
    """Load a preset and return it with its provenance table."""
    path = preset_path(name_or_path)
    data = read_toml(path)
    provenance = data.pop("provenance", None)
    if not isinstance(provenance, dict):
        raise ConfigError(f"{path}: a preset needs a [provenance] table")
    try:  # the values first: a misspelt key is reported as unknown, not as lacking its provenance
        cfg = DrivelineConfig.from_mapping(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    check_provenance(data, provenance, str(path))
    cfg = cfg.replace(base_dir=str(path.parent))
    return cfg, {str(k): str(v) for k, v in provenance.items()}


def load_preset(name_or_path: str | Path) -> DrivelineConfig:
    """The ``DrivelineConfig`` of a shipped preset name (``"paper-14t"``, ``"fmtv"``) or a TOML path."""
    return load_preset_with_provenance(name_or_path)[0]
