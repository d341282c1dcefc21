"""Named, versioned scenario suites (``tcenv/suites/*.toml``)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from tcenv.config.fields import ConfigError, reject_unknown
from tcenv.config.presets import read_toml, shipped_names, shipped_toml
from tcenv.config.scenario import Scenario
from tcenv.paths import PACKAGE_DIR

SUITES_DIR = PACKAGE_DIR / "suites"


@dataclasses.dataclass(frozen=True)
class Suite:
    """A list of scenarios with a name, a version and the preset they are meant for."""

    name: str
    version: str
    description: str
    preset: str
    scenarios: tuple[Scenario, ...]

    def scenario(self, name: str) -> Scenario:
        for s in self.scenarios:
            if s.name == name:
                return s
        names = [s.name for s in self.scenarios]
        raise ConfigError(f"scenario {name!r} is not in suite {self.name!r}: allowed {names}")


def available_suites() -> list[str]:
    """Names of the shipped suites, sorted."""
    return shipped_names(SUITES_DIR)


def load_suite(name_or_path: str | Path) -> Suite:
    """A shipped suite by name (``default``, ``hills``, ``soft-soil``, ``laden``, ``heldout``) or a TOML path."""
    p = shipped_toml(name_or_path, SUITES_DIR, "suite")
    data = read_toml(p)
    reject_unknown(data, ["name", "version", "description", "preset", "scenario"], "suite")
    for key in ("name", "version", "scenario"):
        if key not in data:
            raise ConfigError(f"{p}: suite needs '{key}'")
    rows = data["scenario"]
    if not isinstance(rows, list) or not rows:
        raise ConfigError(f"{p}: a suite needs at least one [[scenario]]")
    scenarios = tuple(Scenario.from_mapping(r, f"scenario[{k}]") for k, r in enumerate(rows))
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ConfigError(f"{p}: scenario names must be unique, got {names}")
    return Suite(str(data["name"]), str(data["version"]), str(data.get("description", "")),
                 str(data.get("preset", "paper-14t")), scenarios)
