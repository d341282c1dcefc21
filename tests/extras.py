"""Optional extras in tests: skipped where not installed, required where CI installed them.

CI's interop stage sets ``TCENV_REQUIRE_EXTRAS`` (comma-separated module names) in the venv it made for
them, so that a broken install there fails instead of skipping.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

import pytest


def require(module: str) -> ModuleType:
    """``module``, imported; a skip of the calling test module where it is missing and not required."""
    if module in os.environ.get("TCENV_REQUIRE_EXTRAS", "").split(","):
        return importlib.import_module(module)
    return pytest.importorskip(module)
