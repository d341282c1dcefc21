"""Where the package keeps its shipped files (data tables and preset TOML files)."""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
DATA_DIR = PACKAGE_DIR / "data"
PRESETS_DIR = PACKAGE_DIR / "presets"
