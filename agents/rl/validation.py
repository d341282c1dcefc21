"""The fixed validation and test sets: randomised scenarios drawn from the training distribution.

Training runs choose between models on the validation set, never on the default or the held-out suite.
The test set is drawn the same way from a seed of its own and is never used for any choice: it reports
how a model does on scenarios nobody looked at. Both are drawn with the env's own scenario sampler
(``AccelerationCore.pick_scenario``) from a seed that the run's metadata records, so the same set comes
back for the same training distribution. An env of many vehicles (``EnvConfig.vehicles``, v4) draws a
vehicle of its set, then ``SCENARIOS_PER_VEHICLE`` scenarios on it (``evaluation_set``). A training weight of
the draws that leaves the task as it is, ``EnvConfig.random_target_distribution``, does not move the sets: they
draw their targets uniformly whatever a run trains on (``task_distribution``), so that runs with and without it
are judged on the same scenarios.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from tcenv.config.driveline import DrivelineConfig
from tcenv.config.presets import load_preset
from tcenv.config.scenario import Scenario
from tcenv.envs.config import EnvConfig
from tcenv.envs.core import AccelerationCore
from tcenv.envs.fleet import Fleet

VALIDATION_SEED = 2026
VALIDATION_SIZE = 128  # many short climbs swing a few per cent each: 32 scenarios chose on noise
TEST_SEED = 4243  # never the validation seed: the test set chooses nothing
TEST_SIZE = 200
#: with many vehicles: scenarios per drawn vehicle (the oracle searches a vehicle's scenarios side by side),
#: and the sets' sizes (16 and 24 vehicles: each vehicle's oracle runs alone, so fewer scenarios than above)
SCENARIOS_PER_VEHICLE = 4
FLEET_VALIDATION_SIZE = 64
FLEET_TEST_SIZE = 96


@dataclasses.dataclass(frozen=True)
class EvaluationSet:
    """Scenarios, each with the vehicle that drives it (``vehicles[i]`` drives ``scenarios[i]``)."""

    name: str
    vehicles: tuple[DrivelineConfig, ...]
    scenarios: tuple[Scenario, ...]

    @classmethod
    def on_vehicle(cls, name: str, vehicle: DrivelineConfig, scenarios: Sequence[Scenario]) -> EvaluationSet:
        """Every scenario on one vehicle (a suite on a preset)."""
        return cls(name, (vehicle,) * len(scenarios), tuple(scenarios))

    @classmethod
    def joined(cls, name: str, sets: Sequence[EvaluationSet]) -> EvaluationSet:
        """One set of ``sets``' scenarios in order, each still with its vehicle (a choice on several at once)."""
        return cls(name, tuple(v for s in sets for v in s.vehicles), tuple(sc for s in sets for sc in s.scenarios))

    @staticmethod
    def parts(sets: Sequence[EvaluationSet]) -> list[slice]:
        """Where each of ``sets`` lies in ``joined(..., sets)``: one slice of its scenario indices per set."""
        ends = np.cumsum([len(s) for s in sets], dtype=int)
        return [slice(int(end) - len(s), int(end)) for s, end in zip(sets, ends, strict=True)]

    def __len__(self) -> int:
        return len(self.scenarios)

    def groups(self) -> list[tuple[DrivelineConfig, list[int]]]:
        """The distinct vehicles (by name, in order of first appearance) and the indices of their scenarios."""
        out: dict[str, tuple[DrivelineConfig, list[int]]] = {}
        for i, v in enumerate(self.vehicles):
            out.setdefault(v.name, (v, []))[1].append(i)
        return list(out.values())

    @property
    def limits(self) -> np.ndarray:
        """Each scenario's time limit (s): a failure's time."""
        return np.array([s.time_limit_s for s in self.scenarios])


def task_distribution(env_config: EnvConfig) -> EnvConfig:
    """``env_config`` with its training weights of the draws undone: the distribution the sets are drawn from.

    ``random_target_distribution = "log-uniform"`` draws more short climbs for training; the task, and so the
    validation and test sets, keep every version's uniform targets.
    """
    return dataclasses.replace(env_config, random_target_distribution="uniform")


def validation_scenarios(env_config: EnvConfig, seed: int = VALIDATION_SEED,
                         size: int = VALIDATION_SIZE, name: str = "validation") -> list[Scenario]:
    """``size`` scenarios drawn as the env ``env_config`` draws its episodes' scenarios, from ``seed``.

    One vehicle (``env_config.preset``); an env of many vehicles draws its sets with ``evaluation_set``.
    """
    if not env_config.randomize:
        raise ValueError("a validation set is drawn from a randomised training distribution: the env config has "
                         "randomize = False")
    if env_config.vehicles is not None:
        raise ValueError(f"env.vehicles = {env_config.vehicles!r}: scenarios of many vehicles come with their "
                         "vehicles, from evaluation_set")
    core = AccelerationCore(task_distribution(env_config), 1, continuous=False)
    rng = np.random.default_rng(seed)
    # named, so that a benchmark of the set keeps one record per scenario
    return [core.pick_scenario(rng, None).replace(name=f"{name}-{i:03d}") for i in range(size)]


def evaluation_set(env_config: EnvConfig, seed: int = VALIDATION_SEED, size: int | None = None,
                   name: str = "validation") -> EvaluationSet:
    """``size`` scenarios of the training distribution from ``seed``, with their vehicles.

    One vehicle: ``validation_scenarios`` on ``env_config.preset`` (``size`` default ``VALIDATION_SIZE``).
    Many (``env_config.vehicles``): a vehicle drawn uniformly from the set, as the env draws it, then
    ``SCENARIOS_PER_VEHICLE`` scenarios on it, until ``size`` (default ``FLEET_VALIDATION_SIZE``).
    """
    if env_config.vehicles is None:
        return EvaluationSet.on_vehicle(name, load_preset(env_config.preset), validation_scenarios(
            env_config, seed, VALIDATION_SIZE if size is None else size, name))
    if not env_config.randomize:
        raise ValueError("a validation set is drawn from a randomised training distribution: the env config has "
                         "randomize = False")
    size = FLEET_VALIDATION_SIZE if size is None else size
    fleet = Fleet(task_distribution(env_config), continuous=False, version=0)
    rng = np.random.default_rng(seed)
    vehicles: list[DrivelineConfig] = []
    scenarios: list[Scenario] = []
    while len(scenarios) < size:
        k = int(rng.integers(len(fleet)))
        core = fleet.core(k)
        for _ in range(min(SCENARIOS_PER_VEHICLE, size - len(scenarios))):
            scenarios.append(core.pick_scenario(rng, None).replace(name=f"{name}-{len(scenarios):03d}"))
            vehicles.append(fleet.members[k].config)
    return EvaluationSet(name, tuple(vehicles), tuple(scenarios))


def set_label(env_config: EnvConfig) -> str:
    """What a validation set is drawn for, in a column's name: the env's vehicle set, else its preset."""
    return str(env_config.vehicles if env_config.vehicles is not None else env_config.preset)


def with_overrides(env_config: EnvConfig, overrides: Mapping[str, Any]) -> EnvConfig:
    """``env_config`` with ``overrides`` (env config keys) on top, validated again (an unknown key names itself)."""
    return EnvConfig.from_mapping({**env_config.to_mapping(), **overrides})


def validation_configs(env_config: EnvConfig, also: Sequence[Mapping[str, Any]] = ()
                       ) -> list[tuple[str, EnvConfig]]:
    """The configs whose validation sets a run chooses on, with their labels: its own, then ``also``'s.

    ``also``: env config overrides on ``env_config``, each of another set (``{"vehicles": "train-wide",
    "random_follow_vehicle": True}``: the heavy vehicles). Each set needs a label of its own (its vehicles
    or preset): the same set twice would weigh its scenarios twice.
    """
    configs = [env_config, *(with_overrides(env_config, o) for o in also)]
    labels = [set_label(c) for c in configs]
    if len(set(labels)) < len(labels):
        raise ValueError(f"also_validate: the validation sets {labels} repeat one; each set needs its own "
                         "vehicles or preset")
    return list(zip(labels, configs, strict=True))


def fresh_test_scenarios(env_config: EnvConfig) -> list[Scenario]:
    """The test set: ``TEST_SIZE`` scenarios of the training distribution from ``TEST_SEED`` (chooses nothing)."""
    return validation_scenarios(env_config, TEST_SEED, TEST_SIZE, name="test")


def fresh_test_set(env_config: EnvConfig) -> EvaluationSet:
    """The test set with its vehicles (``FLEET_TEST_SIZE`` scenarios with many vehicles; chooses nothing)."""
    size = TEST_SIZE if env_config.vehicles is None else FLEET_TEST_SIZE
    return evaluation_set(env_config, TEST_SEED, size, name="test")
