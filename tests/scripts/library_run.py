"""A tiny validation set for the training scripts of other libraries, with their ``from_scratch`` patched to it.

The scripts import ``from_scratch`` as a top-level module (``scripts/`` is their ``sys.path[0]``): the
patches go to that module, whose ``RunKeeper`` they all train with. The oracle's times are scripted (a
search would cost minutes on a fresh machine); the policy's are real, and every call is recorded.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def import_script(name: str, monkeypatch: Any) -> ModuleType:
    """``scripts/<name>.py`` imported as the scripts import each other (``scripts/`` on ``sys.path``)."""
    monkeypatch.syspath_prepend(str(SCRIPTS))
    return importlib.import_module(name)


def patched_script(name: str, monkeypatch: Any) -> tuple[ModuleType, list[np.ndarray]]:
    """``scripts/<name>.py`` as a module, and the list that collects the policy's times of every validation."""
    from agents.rl.validation import EvaluationSet
    from tcenv.config.presets import load_preset
    from tcenv.config.scenario import Scenario

    module = import_script(name, monkeypatch)
    fs = sys.modules["from_scratch"]
    es = EvaluationSet.on_vehicle("validation", load_preset("paper-14t"),
                                  [Scenario(target_speed_kmh=10.0), Scenario(grade_pct=8.0, target_speed_kmh=15.0)])
    real = fs.policy_times
    seen: list[np.ndarray] = []

    def times(policy: Any, eval_set: Any, config: Any) -> np.ndarray:
        seen.append(real(policy, eval_set, config))
        return seen[-1]

    monkeypatch.setattr(fs, "evaluation_set", lambda config: es)
    monkeypatch.setattr(fs, "set_oracle_times", lambda eval_set, config: np.array([2.0, 6.0]))
    monkeypatch.setattr(fs, "policy_times", times)
    # the final sets: the validation set again, so that a reloaded model can be held against its evaluation
    monkeypatch.setattr(fs, "suite_figures", lambda policy, config, sets: {"times": real(policy, es, config).tolist()})
    return module, seen


def check_kept_models(rec: dict[str, Any], seen: list[np.ndarray], eval_every: int) -> None:
    """The record of a two-evaluation run: the kept model and the checkpoint's, reloaded, drive as when kept."""
    validations = seen  # the final sets' runs are not recorded there
    assert len(validations) == 2 and rec["timesteps"] == 2 * eval_every, (len(validations), rec["timesteps"])
    kept = rec["best_timesteps"] // eval_every - 1
    assert rec["suites"]["times"] == validations[kept].tolist()
    assert 0.0 < rec["validation_wall_s"] < rec["train_wall_s"]
    (ck,) = rec["checkpoints"]
    assert ck["best_timesteps"] == eval_every  # the budget falls before the second validation
    assert ck["suites"]["times"] == validations[0].tolist()


def check_also_validate_from_the_command_line(name: str, monkeypatch: Any, tmp_path: Path) -> None:
    """``scripts/<name>.py --also-validate JSON`` reaches its ``train`` as the last argument, parsed."""
    import inspect

    script = import_script(name, monkeypatch)
    got: list[tuple[Any, ...]] = []
    # the last positional parameter of the script's train is the one the command line fills
    assert list(inspect.signature(script.train).parameters)[-1] == "also_validate"
    monkeypatch.setattr(script, "train", lambda *args: got.append(args) or {})
    wide = '{"vehicles": "train-wide", "random_follow_vehicle": true}'
    monkeypatch.setattr(sys, "argv", [f"{name}.py", "--out", str(tmp_path), "--also-validate", wide])
    script.main()
    assert got[0][-1] == ({"vehicles": "train-wide", "random_follow_vehicle": True},)
