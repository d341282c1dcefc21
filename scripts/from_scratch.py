"""From-scratch SB3 training on the v1 envs, as a user trains them; gaps to the oracle.

    python scripts/from_scratch.py --algo ppo --seed 0 [--minutes 10] [--out out/from_scratch]
    python scripts/from_scratch.py --seed 0 --minutes inf --timesteps 15e6    # a step budget, no clock
    python scripts/from_scratch.py --algo ppo_mask      # sb3-contrib MaskablePPO, the env's action masks
    python scripts/from_scratch.py --algo sac           # SAC on tcenv/AccelerationContinuous-v1
    python scripts/from_scratch.py --env-id tcenv/Acceleration-v3 --native --seed 0   # v3's recipe (0.15.0)
    python scripts/from_scratch.py --env-id tcenv/Acceleration-v3 --native --seed 0 --select-on mean_scenario_gap \
        --config '{"observation_lockup_reach": true, "action_shape": "joint"}' \
        --hyperparams agents/rl/hyperparams/ablations/v3_lr_1e-3.yml --average-weights 0.95 --settle-lr 0.3
                                                        # the README's recipe (0.22.0)
    python scripts/from_scratch.py --table out/from_scratch     # the markdown table of finished runs
    python scripts/from_scratch.py --validate RUN [RUN ...] [--config JSON]   # best models on a validation set
    python scripts/from_scratch.py --validate RUN --worst 10    # ... and where their per-scenario gap comes from
    python scripts/from_scratch.py --validate RUN --budget 4e6  # ... the models kept by 4 M steps
    python scripts/from_scratch.py --validate RUN --lockup-within 0.5 [--on default]   # what a last lock-up is worth
    python scripts/from_scratch.py ... --average-weights 0.95   # validate and keep the weights' moving average
    python scripts/from_scratch.py ... --settle-lr 0.3   # the learning rate x0.3 once validation is within 2 %
    python scripts/from_scratch.py ... --settle-ent 0    # ... or no entropy bonus from then on
    python scripts/from_scratch.py ... --also-validate '{"vehicles": "train-wide", "random_follow_vehicle": true}'
                                                         # ... chosen on the heavy vehicles' validation set too

No teacher, no demonstrations, no warm start: the algorithm with the hyperparameters of
``agents/rl/hyperparams/from_scratch*.yml`` (RL Zoo format, under the env id; ``ppo_mask`` is RL Zoo's
name of MaskablePPO) on ``make_vec_env`` of the registered id with its defaults. Every
``--eval-every`` timesteps the deterministic policy runs a fixed validation set of randomised
scenarios drawn from the training distribution (seed ``VALIDATION_SEED``); the best model on it is
kept, by its mean time (``--select-on mean_scenario_gap``: by the mean of the per-scenario gaps to
the oracle, as ``tcenv train`` chooses; ``reached_then_gap``: the most targets reached, then that gap,
as the shipped ``ppo-v1`` was chosen; the figures are recorded at every evaluation). That model then runs
the default and the held-out suites once, under the same TCU protections as the env, beside the
oracle; both gap figures are reported (the gap of the mean time and the mean of the per-scenario gaps,
failures counted at the scenario's time limit).
Wall time counts everything: numba compilation, training and evaluations; not the oracle's search of
the validation set, the choice's reference (cached after the first run of a training distribution).
``RunKeeper`` does the validating, keeping and recording; ``scripts/torchrl_ppo.py`` and
``scripts/rlgames_ppo.py`` train with it too, so that their records compare with SB3's in ``--table``.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import itertools
import json
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.gaps import (
    STABILITY_WITHIN_PCT,
    WITHIN_PCT,
    first_within,
    gaps,
    largest_after_first_within,
    mean_scenario_gap_pct,
    scenario_gaps_pct,
)
from agents.rl.evaluation import policy_times, set_oracle_times
from agents.rl.selection import SELECT_ON, selection_key
from agents.rl.validation import (
    VALIDATION_SEED,
    VALIDATION_SIZE,
    EvaluationSet,
    evaluation_set,
    fresh_test_set,
    validation_configs,
    validation_scenarios,
)
from tcenv.config.presets import load_preset
from tcenv.units import kmh_to_m_s

HYPERPARAMS = Path(__file__).resolve().parents[1] / "agents" / "rl" / "hyperparams" / "from_scratch.yml"


def _run_times(policy: Any, scenarios: list[Any], env_config: Any) -> np.ndarray:
    """Time to target per scenario (the time limit where not reached), under the env's protections."""
    from tcenv.sim.run import accelerate

    res = accelerate(policy, scenarios, preset=env_config.preset, substep_s=env_config.substep_s,
                     protections=env_config.sim_protections, integrator=env_config.integrator)
    limits = np.array([s.time_limit_s for s in scenarios])
    return np.where(res.reached, res.target_time, limits)


def _sb3_policy(model: Any, obs_rms: Any, env_config: Any, continuous: bool) -> Any:
    """An SB3 model's deterministic policy as a tcenv policy.

    A MaskablePPO model gets the env's action masks here too (``PPOPolicy`` passes them), as in training.
    """
    from agents.rl.ppo import PPOPolicy

    return PPOPolicy.from_model(model, obs_rms, env_config, {"clip_obs": 10.0, "continuous": continuous})


#: the sets a finished run is evaluated on (``--final-sets`` picks some of them)
FINAL_SETS = ("default", "heldout", "test")


def suite_figures(policy: Any, env_config: Any, sets: tuple[str, ...] = FINAL_SETS) -> dict[str, Any]:
    """Both gap figures, the failures and the oracle's mean of ``policy`` on the suites and the test set.

    The default and held-out suites on the env's preset, and the test set of the training distribution
    (``fresh_test_set``: seed ``TEST_SEED``, which chooses nothing; with its vehicles where the env has many);
    ``sets``: which of them. Under the env's rules, beside the oracle's times (cached on disk); a failure
    counts as the scenario's time limit.
    """
    from tcenv.config.suites import load_suite

    out: dict[str, Any] = {}
    preset = load_preset(env_config.preset)
    for name in sets:
        es = fresh_test_set(env_config) if name == "test" else EvaluationSet.on_vehicle(
            name, preset, load_suite(name).scenarios)
        out[name] = figures(list(es.scenarios), policy_times(policy, es, env_config), set_oracle_times(es, env_config))
    return out


#: step budgets whose kept models a run also evaluates at its end (issue 27's figures at 1 M steps)
CHECKPOINTS = (1_000_000,)


#: algorithm -> (SB3 class path, env id, hyperparameter file; RL Zoo's algorithm name)
ALGOS: dict[str, tuple[str, str, str]] = {
    "ppo": ("stable_baselines3:PPO", "tcenv/Acceleration-v1", "from_scratch.yml"),
    "ppo_mask": ("sb3_contrib:MaskablePPO", "tcenv/Acceleration-v1", "from_scratch.yml"),
    "sac": ("stable_baselines3:SAC", "tcenv/AccelerationContinuous-v1", "from_scratch_sac.yml"),
}


#: (algorithm, env id) -> its RL Zoo file where the id is not the algorithm's own (``ALGOS``)
RECIPE_FILES: dict[tuple[str, str], str] = {("ppo", "tcenv/Acceleration-v3"): "from_scratch_v3.yml",
                                            ("ppo", "tcenv/Acceleration-v4"): "from_scratch_v4.yml",
                                            ("ppo", "tcenv/Acceleration-v5"): "from_scratch_v5.yml",
                                            ("ppo", "tcenv/Acceleration-v6"): "from_scratch_v6.yml"}


def hyperparameters(algo: str, path: Path | None = None, env_id: str | None = None) -> dict[str, Any]:
    """The RL Zoo entry of the algorithm's env id, with its string fields parsed as RL Zoo parses them.

    ``path``: another RL-Zoo-format file holding that entry (an ablation); default the algorithm's own.
    ``env_id``: the entry of another id (default the algorithm's, ``ALGOS``).
    """
    import ast

    import yaml

    from agents.rl.training import _linear_schedule, _parse_dict_call

    _, default_id, name = ALGOS[algo]
    env_id = env_id or default_id
    name = RECIPE_FILES.get((algo, env_id), name)
    hp = dict(yaml.safe_load((path or HYPERPARAMS.parent / name).read_text())[env_id])
    norm = hp.get("normalize", False)
    hp["normalize"] = ast.literal_eval(norm) if isinstance(norm, str) else norm
    hp["policy_kwargs"] = _parse_dict_call(hp.get("policy_kwargs", "dict()"))
    for key in ("learning_rate", "clip_range"):
        if isinstance(hp.get(key), str):
            hp[key] = _linear_schedule(hp[key], key)
    return hp


#: SB3's PPO defaults (``stable_baselines3.PPO``'s signature), for what the recipe file leaves out when another
#: library trains the recipe (``scripts/torchrl_ppo.py``, ``scripts/rlgames_ppo.py``)
SB3_PPO_DEFAULTS: dict[str, float] = {"learning_rate": 3e-4, "n_epochs": 10, "gae_lambda": 0.95, "clip_range": 0.2,
                                      "vf_coef": 0.5, "max_grad_norm": 0.5, "ent_coef": 0.0, "gamma": 0.99,
                                      "n_steps": 2048, "batch_size": 64}
#: the hidden layers of SB3's MlpPolicy for PPO, actor and critic each
SB3_PPO_HIDDEN = (64, 64)


def library_recipe(env_id: str, config: dict[str, Any] | None = None) -> tuple[dict[str, Any], Any]:
    """The recipe's settings for another library (the id's file over ``SB3_PPO_DEFAULTS``) and its env (unwrapped).

    The other libraries' scripts take a ``Discrete`` action (v6's, or ``action_shape = "joint"``): another
    action space is refused here, naming it.
    """
    import gymnasium as gym

    import tcenv  # noqa: F401  (registers the ids)

    hp = {**SB3_PPO_DEFAULTS, **hyperparameters("ppo", None, env_id)}
    made = gym.make(env_id, config=config or {}).unwrapped
    if not isinstance(made.action_space, gym.spaces.Discrete):
        raise ValueError(f"{env_id} with {config or {}}: the action space is {made.action_space}; this script takes "
                         "a Discrete one (v6, or the override action_shape = 'joint')")
    return hp, made


def greedy_policy(model: Any, env_config: Any) -> Any:
    """A model with SB3's ``predict`` (its own observation normalisation inside) as a tcenv policy of ``env_config``."""
    from agents.rl.ppo import PPOPolicy

    return PPOPolicy.from_model(model, None, env_config, {"continuous": False})


class RunKeeper:
    """The validation, the kept model and the step-budget checkpoints of one training run, whatever its library.

    Every evaluation runs the deterministic policy on the validation set of the run's training distribution
    (``evaluation_set``, seed ``VALIDATION_SEED``) and keeps the model best by ``select_on``; the library's
    ``save`` writes it as the files ``files`` under ``out``. At each step budget of ``checkpoints`` the files
    kept so far are copied aside (``checkpoint_<budget>_<file>``): what a run of that budget would have kept.
    ``finish`` runs the kept models on the final sets and writes ``record.json`` and ``learning_curve.csv``.
    The oracle's search of the validation set is the choice's reference, not the run's work (searched once per
    training distribution, then cached): the clock (``t_start``, a ``time.perf_counter`` value) skips it.
    """

    def __init__(self, env_config: Any, out: Path, select_on: str, checkpoints: tuple[int, ...],
                 files: tuple[str, ...], t_start: float, also_validate: tuple[dict[str, Any], ...] = ()) -> None:
        if select_on not in SELECT_ON:
            raise ValueError(f"select_on = {select_on!r}: allowed {', '.join(SELECT_ON)}")
        self.env_config, self.out, self.select_on, self.files = env_config, out, select_on, files
        # the run's own set first, then each of ``also_validate``'s (env config overrides on the run's config):
        # the choice is on all of them as one set, every scenario counting alike
        labels, configs = zip(*validation_configs(env_config, also_validate), strict=True)
        sets = [evaluation_set(c) for c in configs]
        self.validation = EvaluationSet.joined("validation", sets)
        t_oracle = time.perf_counter()
        self.val_oracle = np.concatenate([set_oracle_times(es, c) for es, c in zip(sets, configs, strict=True)])
        self.t_start = t_start + time.perf_counter() - t_oracle
        #: (label, scenario indices) of each set: its own columns in the curve where there are several
        self.parts = list(zip(labels, EvaluationSet.parts(sets), strict=True))
        self.set_records = [{"label": label, "overrides": dict(o), "scenarios": len(es),
                             "oracle_mean_time_s": float(self.val_oracle[part].mean())}
                            for (label, part), es, o in zip(self.parts, sets, ({}, *also_validate), strict=True)]
        self.pending = sorted(int(c) for c in checkpoints)
        self.curve: list[dict[str, float]] = []
        self.best: dict[str, Any] = {"score": (np.inf, np.inf)}
        self.kept: list[dict[str, Any]] = []  # the checkpoints reached: what was kept by then
        self.validation_s = 0.0  # wall time inside the validation runs: the rest is the library's training
        out.mkdir(parents=True, exist_ok=True)

    def elapsed_s(self) -> float:
        """Wall time of the run so far (s), the oracle's search excluded."""
        return time.perf_counter() - self.t_start

    def validation_times(self, policy: Any) -> np.ndarray:
        """``policy``'s times on the validation set (s; the limit where not reached), timed as validation."""
        t_validation = time.perf_counter()
        t = policy_times(policy, self.validation, self.env_config)
        self.validation_s += time.perf_counter() - t_validation
        return t

    def evaluate(self, timesteps: int, policy: Any, save: Any, also: dict[str, float] | None = None
                 ) -> dict[str, float]:
        """One validation run of ``policy`` after ``timesteps``; ``save(out)`` writes the model if it is the best.

        ``also``: further columns of the learning curve (a diagnosis's; they choose nothing).
        """
        t = self.validation_times(policy)
        row = {"timesteps": timesteps, "wall_s": self.elapsed_s(), "validation_mean_time_s": float(t.mean()),
               "validation_reached": int(np.sum(t < self.validation.limits)),
               "validation_mean_scenario_gap_pct": mean_scenario_gap_pct(t, self.val_oracle)}
        if len(self.parts) > 1:  # each set's own figure beside the joint one that chooses
            for label, part in self.parts:
                row[f"validation_{label}_mean_scenario_gap_pct"] = mean_scenario_gap_pct(t[part], self.val_oracle[part])
                row[f"validation_{label}_reached"] = int(np.sum(t[part] < self.validation.limits[part]))
        row.update(also or {})
        self.curve.append(row)
        print(json.dumps(row), flush=True)
        score = selection_key(self.select_on, row["validation_mean_time_s"], row["validation_reached"],
                              row["validation_mean_scenario_gap_pct"])
        if score < self.best["score"]:
            self.best.update(score=score, time=row["validation_mean_time_s"], reached=row["validation_reached"],
                             gap=row["validation_mean_scenario_gap_pct"], timesteps=timesteps,
                             by_set={label: row[f"validation_{label}_mean_scenario_gap_pct"]
                                     for label, _ in self.parts if len(self.parts) > 1})
            save(self.out)
        while self.pending and timesteps >= self.pending[0]:
            budget = self.pending.pop(0)
            for name in self.files:
                if (self.out / name).is_file():
                    shutil.copyfile(self.out / name, self.out / f"checkpoint_{budget}_{name}")
            self.kept.append({"budget_timesteps": budget, "timesteps": timesteps, "wall_s": row["wall_s"],
                              "best_timesteps": self.best["timesteps"],
                              "validation_best_mean_time_s": self.best["time"],
                              "validation_best_mean_scenario_gap_pct": self.best["gap"]})
        return row

    def finish(self, load: Any, final_sets: tuple[str, ...], timesteps: int, about: dict[str, Any]
               ) -> dict[str, Any]:
        """Run the kept models on ``final_sets``; write and return the record (``about``: the run's own fields).

        ``load(prefix)``: the policy of the model saved under the files ``prefix + name`` (``""``: the kept one).
        """
        from agents.rl.training import library_versions

        trained_s = self.elapsed_s()
        suites = suite_figures(load(""), self.env_config, final_sets)
        for ck in self.kept:
            ck["suites"] = suite_figures(load(f"checkpoint_{ck['budget_timesteps']}_"), self.env_config, final_sets)
        best = self.best
        # the libraries with torch's CPU kernels: a run reproduces to the digit only where they are the same
        record = {**about, "libraries": library_versions(), "timesteps": timesteps,
                  "best_timesteps": best.get("timesteps"), "train_wall_s": trained_s, "total_wall_s": self.elapsed_s(),
                  "validation_wall_s": self.validation_s, "validation_seed": VALIDATION_SEED,
                  "selected_on": self.select_on, "validation_best_mean_time_s": best.get("time"),
                  "validation_best_mean_scenario_gap_pct": best.get("gap"),
                  "validation_best_reached": best.get("reached"),
                  "validation_oracle_mean_time_s": float(self.val_oracle.mean()),
                  "validation_sets": self.set_records,
                  "validation_best_mean_scenario_gap_pct_by_set": best.get("by_set", {}),
                  "suites": suites, "checkpoints": self.kept}
        (self.out / "record.json").write_text(json.dumps(record, indent=2))
        with (self.out / "learning_curve.csv").open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(self.curve[0]))
            w.writeheader()
            w.writerows(self.curve)
        return record


def train(algo: str, seed: int, minutes: float, eval_every: int, out: Path, config: dict[str, Any] | None = None,
          hyperparams: Path | None = None, select_on: str = "mean_time",
          timesteps: int | None = None, env_id: str | None = None, native: bool = False,
          final_sets: tuple[str, ...] = FINAL_SETS, checkpoints: tuple[int, ...] = CHECKPOINTS,
          average_decay: float | None = None, settle: tuple[float, float] | None = None,
          also_validate: tuple[dict[str, Any], ...] = ()) -> dict[str, Any]:
    """Train one seed; returns (and writes) its record.

    ``config``: overrides of the env's defaults; ``hyperparams``: another RL-Zoo-format file (ablations);
    ``select_on``: the validation figure that picks the best model, one of ``SELECT_ON``; ``timesteps``: the
    run's length in place of the file's ``n_timesteps`` (the schedules stretch with it, as in RL Zoo's
    ``-n``); it stops at whichever comes first, ``timesteps`` or ``minutes`` (``inf``: no wall budget).
    ``env_id``: train on this id (its entry in the file; default the algorithm's id). ``native``: the env's
    native vector env (``agents.rl.sb3_vec_env.NativeVecEnv``: one batched simulator for the file's
    ``n_envs``) in place of ``make_vec_env``'s ``DummyVecEnv`` of single envs; the same MDP. ``final_sets``:
    the sets of ``FINAL_SETS`` the kept model runs at the end. ``checkpoints``: step budgets (timesteps) at
    which the model kept so far (the best on validation up to then: what a run of that budget would have
    kept) is copied aside; at the end it runs the final sets too (``record["checkpoints"]``); ``RunKeeper`` keeps.
    ``average_decay``: validate and keep the exponential moving average of the policy's weights with this
    decay per PPO update (``agents.rl.weight_average``) in place of the live weights; the training is the same,
    and the learning curve has the live weights' figure beside it (``live_validation_mean_scenario_gap_pct``).
    ``settle``: ``(lr_factor, ent_factor)``; once a validation figure (the mean per-scenario gap of the weights
    validated) first gets within ``agents.gaps.STABILITY_WITHIN_PCT``, every later update takes these factors
    of the learning rate and of the entropy coefficient (``agents.rl.settle.Settle``); the curve's
    ``learning_rate`` and ``ent_coef`` columns and the record's ``settled_at_timesteps`` say when.
    ``also_validate``: env config overrides, each of another validation set (``{"vehicles": "train-wide",
    "random_follow_vehicle": True}``: the heavy vehicles too) drawn as the run's own is and joined to it: the
    model kept is the best on all of them together (``RunKeeper``); the curve has each set's figure too.
    """
    if settle is not None and algo == "sac":  # SAC tunes its entropy coefficient itself ("auto")
        raise ValueError("settle: an option of PPO's (ppo, ppo_mask), not of sac")
    t_start = time.perf_counter()
    import importlib

    import gymnasium as gym
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    import tcenv  # noqa: F401  (registers the ids)

    cls_path, default_id, _ = ALGOS[algo]
    env_id = env_id or default_id
    module, _, cls_name = cls_path.partition(":")
    algo_cls = getattr(importlib.import_module(module), cls_name)
    hp = hyperparameters(algo, hyperparams, env_id)
    made = gym.make(env_id, config=config or {}).unwrapped
    env_config = made.config
    continuous = bool(made.continuous)
    keeper = RunKeeper(env_config, out, select_on, checkpoints, ("best_model.zip", "vecnormalize.pkl"), t_start,
                       also_validate)
    n_envs = int(hp.pop("n_envs", 1))
    if native:
        from stable_baselines3.common.vec_env import VecMonitor

        from agents.rl.sb3_vec_env import NativeVecEnv
        from tcenv.envs.registration import env_version

        venv = VecMonitor(NativeVecEnv(n_envs, config or {}, continuous=continuous, version=env_version(env_id)))
        venv.seed(seed)
    else:
        venv = make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs={"config": config or {}})
    norm = hp.pop("normalize")
    venv = VecNormalize(venv, **norm) if norm else venv
    file_timesteps = int(hp.pop("n_timesteps"))
    total = file_timesteps if timesteps is None else int(timesteps)
    policy_name = hp.pop("policy")
    hp.pop("env_kwargs", None)
    model = algo_cls(policy_name, venv, seed=seed, verbose=0, device="cpu", **hp)
    deadline = keeper.t_start + 60.0 * minutes
    if average_decay is not None:
        from agents.rl.weight_average import WeightAverage

        average = WeightAverage(model.policy, average_decay)
    else:
        average = None
    if settle is not None:
        from agents.rl.settle import Settle

        settling: Settle | None = Settle(*settle)
        model.lr_schedule = settling.schedule(model.lr_schedule)  # read at every update (_update_learning_rate)
        ent_coef = float(model.ent_coef)
    else:
        settling = None

    def save(where: Path) -> None:
        model.save(where / "best_model.zip")
        if isinstance(venv, VecNormalize):
            venv.save(str(where / "vecnormalize.pkl"))

    class Validate(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_eval = eval_every
            self.updates_seen = 0

        def _on_rollout_start(self) -> None:
            # after each PPO update (SB3 counts its epochs in _n_updates): one step of the average
            if average is not None and self.model._n_updates != self.updates_seen:
                self.updates_seen = self.model._n_updates
                average.update()

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_eval or time.perf_counter() > deadline:
                self.next_eval += eval_every
                obs_rms = venv.obs_rms if isinstance(venv, VecNormalize) else None
                also = None
                if average is not None:  # the live weights' figure beside the average's, for the comparison
                    live = keeper.validation_times(_sb3_policy(self.model, obs_rms, env_config, continuous))
                    also = {"live_validation_mean_scenario_gap_pct": mean_scenario_gap_pct(live, keeper.val_oracle)}
                if settling is not None:  # the settings the updates up to this evaluation took
                    also = {**(also or {}), "learning_rate": self.model.lr_schedule(
                        self.model._current_progress_remaining), "ent_coef": float(self.model.ent_coef)}
                with contextlib.nullcontext() if average is None else average.swapped_in():
                    row = keeper.evaluate(self.num_timesteps,
                                          _sb3_policy(self.model, obs_rms, env_config, continuous), save, also)
                if settling is not None and settling.observe(row["validation_mean_scenario_gap_pct"],
                                                             self.num_timesteps):
                    self.model.ent_coef = settling.ent_coef(ent_coef)  # PPO.train reads the attribute
            return time.perf_counter() < deadline

    model.learn(total_timesteps=total, callback=Validate())

    def load(prefix: str) -> Any:
        kept_model = algo_cls.load(out / f"{prefix}best_model.zip", device="cpu")
        obs_rms = VecNormalize.load(str(out / f"{prefix}vecnormalize.pkl"), venv).obs_rms if norm else None
        return _sb3_policy(kept_model, obs_rms, env_config, continuous)

    about = {"algo": f"sb3-{algo}", "env_id": env_id, "vec_env": "native" if native else "make_vec_env",
             "config_overrides": config or {},
             "hyperparams": str(hyperparams) if hyperparams else RECIPE_FILES.get((algo, env_id), ALGOS[algo][2]),
             "seed": seed, **({} if average_decay is None else {"weight_average_decay": average_decay}),
             **({} if settling is None else {
                 "settle_lr_factor": settling.lr_factor, "settle_ent_factor": settling.ent_factor,
                 "settle_within_pct": settling.within_pct, "settled_at_timesteps": settling.settled_at})}
    return keeper.finish(load, final_sets, int(model.num_timesteps), about)


class LockupNearTarget:
    """A diagnostic, not a policy to ship: ``policy`` with the lock-up commanded within ``within_kmh`` of the target.

    What the oracle's last-moment lock-up is worth to a learned policy that never closes it there
    (docs/results.md, 0.9.0): engaging the lock-up turns the engine's speed above the turbine's into vehicle
    speed within two control periods, on the short climbs that end near their top speed.
    """

    def __init__(self, policy: Any, within_kmh: float) -> None:
        self.policy = policy
        self.within_m_s = float(kmh_to_m_s(within_kmh))
        self.name = f"{getattr(policy, 'name', 'policy')} + lock-up within {within_kmh:g} km/h"

    def reset(self, sim: Any) -> None:
        self.policy.reset(sim)
        self.target_m_s = kmh_to_m_s([s.target_speed_kmh for s in sim.scenarios])

    def act(self, readout: Any) -> np.ndarray:
        u = np.array(self.policy.act(readout), dtype=float).reshape(-1, 3)
        u[readout.speed >= self.target_m_s - self.within_m_s, 1] = 1.0
        return u


#: the scenario sets ``best_model_times`` runs on: the validation set, or a named suite
SETS = ("validation", *FINAL_SETS)  # the sets --validate can run (models are chosen on the first)


def best_model_times(run: Path, config: dict[str, Any] | None = None, on: str = "validation",
                     lockup_within_kmh: float | None = None,
                     budget: int | None = None) -> tuple[list[Any], np.ndarray, np.ndarray]:
    """The scenarios, an SB3 run's best model's time on each and the oracle's (limits where failed).

    ``on="validation"``: the set drawn from the training distribution of v1 with ``config``'s overrides
    (seed ``VALIDATION_SEED``), whatever the run trained on, so that runs of different distributions are
    compared on one set; models are chosen on it. ``"default"`` / ``"heldout"``: that suite, to diagnose a
    chosen model; ``"test"``: the test set (``fresh_test_set``, which chooses nothing). The model acts in the
    action modes of its own run's overrides.
    ``lockup_within_kmh``: the model with ``LockupNearTarget``'s rule on top. ``budget``: the model the run
    had kept by that many steps (its ``--checkpoints`` copy), so that runs of unequal lengths compare at
    equal steps.
    """
    if on not in SETS:
        raise ValueError(f"on = {on!r}: allowed {', '.join(SETS)}")
    import importlib

    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import tcenv  # noqa: F401
    from agents.rl.training import oracle_times
    from tcenv.config.suites import load_suite

    record = json.loads((run / "record.json").read_text())
    cls_path, default_id, _ = ALGOS[record["algo"].removeprefix("sb3-")]
    env_id = record.get("env_id", default_id)  # the algorithm's id in records that do not name theirs
    module, _, cls_name = cls_path.partition(":")
    prefix = "" if budget is None else f"checkpoint_{budget}_"
    if not (run / f"{prefix}best_model.zip").is_file():
        kept = sorted(int(c["budget_timesteps"]) for c in record.get("checkpoints", []))
        raise SystemExit(f"{run}: no model kept by {budget} steps: allowed --budget one of {kept}")
    model = getattr(importlib.import_module(module), cls_name).load(run / f"{prefix}best_model.zip", device="cpu")
    norm = run / f"{prefix}vecnormalize.pkl"
    # the run's own overrides shape its observation (a hidden context, say): its envs are the ones to load onto
    overrides = record.get("config_overrides") or {}
    obs_rms = (VecNormalize.load(str(norm), DummyVecEnv([lambda: gym.make(env_id, config=overrides)])).obs_rms
               if norm.is_file() else None)
    made = gym.make(env_id, config=config or {}).unwrapped
    # the model acts as it was trained to (its action modes), whatever set it runs
    trained = gym.make(env_id, config=record.get("config_overrides") or {}).unwrapped
    policy = _sb3_policy(model, obs_rms, trained.config, bool(made.continuous))
    if lockup_within_kmh is not None:
        policy = LockupNearTarget(policy, lockup_within_kmh)
    if on == "test" or (on == "validation" and made.config.vehicles is not None):  # each scenario with its vehicle
        es = fresh_test_set(made.config) if on == "test" else evaluation_set(made.config)
        return list(es.scenarios), policy_times(policy, es, made.config), set_oracle_times(es, made.config)
    scenarios = validation_scenarios(made.config) if on == "validation" else list(load_suite(on).scenarios)
    t = _run_times(policy, scenarios, made.config)
    return scenarios, t, oracle_times(scenarios, made.config)


def validation_figures(run: Path, config: dict[str, Any] | None = None) -> dict[str, Any]:
    """Both gap figures and the failures of an SB3 run's best model on a validation set, beside the oracle.

    The set is ``best_model_times``' validation set.
    """
    return figures(*best_model_times(run, config))


def figures(scenarios: list[Any], times_s: np.ndarray, oracle_s: np.ndarray) -> dict[str, Any]:
    """Both gap figures, the failures (times at the scenario's limit) and the oracle's mean time."""
    limits = np.array([s.time_limit_s for s in scenarios])
    return {**gaps(times_s, oracle_s), "failed": int(np.sum(times_s >= limits)),
            "oracle_mean_time_s": float(np.mean(oracle_s))}


#: the oracle's times (s) that bound the bands of ``breakdown``: short climbs first, long runs last
LENGTH_BANDS_S = (0.0, 3.0, 6.0, 10.0, 20.0, float("inf"))


def breakdown(scenarios: list[Any], times_s: np.ndarray, oracle_s: np.ndarray, worst: int) -> str:
    """Markdown: the per-scenario gaps by the oracle's time (``LENGTH_BANDS_S``), then the ``worst`` scenarios.

    Where a policy loses time: the mean of the per-scenario gaps weighs a 3 s climb as much as a 40 s run.
    """
    gap = scenario_gaps_pct(times_s, oracle_s)
    lines = ["| oracle's time | scenarios | mean per-scenario gap | median | worst |", "|---|---|---|---|---|"]
    for lo, hi in itertools.pairwise(LENGTH_BANDS_S):
        band = (oracle_s >= lo) & (oracle_s < hi)
        if band.any():
            label = f"{lo:g}-{hi:g} s" if np.isfinite(hi) else f"{lo:g} s and more"
            lines.append(f"| {label} | {int(band.sum())} | {gap[band].mean():+.2f} % | {np.median(gap[band]):+.2f} % | "
                         f"{gap[band].max():+.2f} % |")
    lines += ["", "| scenario | grade % | soil | payload kg | start km/h | target km/h | oracle s | policy s | gap |",
              "|---|---|---|---|---|---|---|---|---|"]
    for i in np.argsort(-gap)[:worst]:
        s = scenarios[i]
        lines.append(f"| {s.name} | {s.grade_pct:.1f} | {s.soil} | {s.payload_kg:.0f} | {s.start_speed_kmh:.1f} | "
                     f"{s.target_speed_kmh:.1f} | {oracle_s[i]:.2f} | {times_s[i]:.2f} | {gap[i]:+.1f} % |")
    return "\n".join(lines)


def evaluate_cleanrl(run: Path) -> dict[str, Any]:
    """Gaps of a ``scripts/cleanrl_ppo.py`` run (its ``agent.pt``) on the default and held-out suites (record.json).

    The greedy action of each component, on observations normalised with the run's statistics (as
    Gymnasium's ``NormalizeObservation`` does), decoded as the env does.
    """
    import gymnasium as gym
    import torch

    import tcenv  # noqa: F401
    from agents.base import Policy
    from tcenv.envs.actions import decode_for_readout
    from tcenv.envs.observation import build_observation, observation_scales

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from cleanrl_ppo import Agent

    saved = torch.load(run / "agent.pt", weights_only=False)
    env_config = gym.make(saved["env_id"]).unwrapped.config
    agent = Agent(len(saved["obs_mean"]), np.array(saved["nvec"]))
    agent.load_state_dict(saved["agent"])
    mean, std = saved["obs_mean"], np.sqrt(saved["obs_var"] + 1e-8)

    class Greedy(Policy):
        name = "cleanrl-ppo"

        def reset(self, sim: Any) -> None:
            self.sim = sim
            self.scales = observation_scales(sim.driveline.engine.omega_rated, env_config.time_budget_s)

        def act(self, readout: Any) -> np.ndarray:
            obs = (build_observation(self.sim, self.scales) - mean) / std
            with torch.no_grad():
                a, *_ = agent.act(torch.as_tensor(obs, dtype=torch.float32), greedy=True)
            return decode_for_readout(a.numpy(), False, env_config, readout)

    suites = suite_figures(Greedy(), env_config)
    record = {"algo": "cleanrl-style ppo", "env_id": saved["env_id"], "seed": int(run.name.rsplit("seed", 1)[-1]),
              "timesteps": int(saved["timesteps"]), "total_wall_s": float(saved["wall_s"]), "suites": suites}
    (run / "record.json").write_text(json.dumps(record, indent=2))
    return record


def plot(root: Path, out: Path) -> None:
    """Validation mean time against wall time of every SB3 run under ``root``, the oracle's as a line.

    Runs that recorded the mean per-scenario gap at each evaluation (0.11.0 on) get a second panel with it.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = [(p.parent, rows) for p in sorted(root.glob("*/learning_curve.csv"))
              if (rows := list(csv.DictReader(p.open()))) and "validation_mean_time_s" in rows[0]]
    with_gap = any("validation_mean_scenario_gap_pct" in rows[0] for _, rows in curves)
    fig, axes = plt.subplots(1, 2 if with_gap else 1, figsize=(12 if with_gap else 7, 4), squeeze=False)
    ax = axes[0, 0]
    oracle = None
    for run, rows in curves:
        minutes = [float(r["wall_s"]) / 60 for r in rows]
        ax.plot(minutes, [float(r["validation_mean_time_s"]) for r in rows], label=run.name, marker=".")
        if "validation_mean_scenario_gap_pct" in rows[0]:
            axes[0, 1].plot(minutes, [float(r["validation_mean_scenario_gap_pct"]) for r in rows],
                            label=run.name, marker=".")
        rec = run / "record.json"
        if rec.is_file():
            oracle = json.loads(rec.read_text()).get("validation_oracle_mean_time_s", oracle)
    if oracle is not None:
        ax.axhline(oracle, color="k", ls="--", lw=1, label="oracle")
    ax.set_ylabel(f"validation mean time, s ({VALIDATION_SIZE} random scenarios)")
    ax.set_ylim(bottom=0)
    if with_gap:
        # a failure (counted at the time limit) is hundreds of per cent: a log axis keeps the tail legible
        axes[0, 1].set_yscale("symlog", linthresh=1.0)
        axes[0, 1].set_ylabel("validation mean per-scenario gap to the oracle, %")
    for a in axes[0]:
        a.set_xlabel("wall time, min (2 cores)")
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)


def table(root: Path) -> str:
    """The markdown table of every ``record.json`` under ``root``."""
    lines = ["| algorithm | env | seed | timesteps | wall (all) | "
             "default: gap of mean / mean per-scenario gap / failed | held-out: same | test: same |",
             "|---|---|---|---|---|---|---|---|"]
    for _, r in _records(root):
        # the test set's figures from 0.15.0 on (earlier records have the two suites only)
        lines.append(f"| {_algo_label(r)} | {_env_label(r)} | {r['seed']} | {r['timesteps']:,} | "
                     f"{r['total_wall_s'] / 60:.1f} min | {' | '.join(_suite_cells(r['suites']))} |")
    return "\n".join(lines)


def _records(root: Path) -> list[tuple[Path, dict[str, Any]]]:
    """Every run directory under ``root`` with its ``record.json``, in name order."""
    return [(p.parent, json.loads(p.read_text())) for p in sorted(root.glob("*/record.json"))]


def summary(root: Path) -> str:
    """Markdown: per recipe (algorithm, env and overrides) the medians over its seeds under ``root``.

    Issue 27's columns: steps/s, the steps and minutes to within ``WITHIN_PCT`` on validation (the median
    where every seed got there, else how many did), both gap figures on the suites for the models kept
    by 1 M steps (``--checkpoints``) and at the end, and the stability goal's figure: per seed, the largest
    validation figure after its first within ``STABILITY_WITHIN_PCT`` ('-' for a seed never within it, or
    with no evaluation after it).
    """
    groups: dict[str, list[tuple[dict[str, Any], list[tuple[float, float, float]]]]] = {}
    for run, r in _records(root):
        rows = list(csv.DictReader((run / "learning_curve.csv").open()))
        curve = [(float(x["timesteps"]), float(x["wall_s"]), float(x["validation_mean_scenario_gap_pct"]))
                 for x in rows if "validation_mean_scenario_gap_pct" in x]
        groups.setdefault(f"{_algo_label(r)} | {_env_label(r)}", []).append((r, curve))

    def med(values: list[float]) -> float:
        return float(np.median(values))

    def suite_cell(suites: list[dict[str, Any]], name: str) -> str:
        got = [s[name] for s in suites if name in s]
        if len(got) < len(suites):
            return "-"
        return (f"{med([g['gap_mean_time_pct'] for g in got]):+.2f} % / "
                f"{med([g['mean_scenario_gap_pct'] for g in got]):+.2f} %")

    lines = ["| recipe | env | seeds | steps/s | steps, minutes to within 5 / 2 / 1 % (validation) | "
             "validation, kept | at 1 M steps: default | held-out | at the end: default | held-out | test | "
             f"largest later gap after the first within {STABILITY_WITHIN_PCT:g} %, per seed |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for label, runs in groups.items():
        within = []
        for pct in WITHIN_PCT:
            hits = [first_within(curve, pct) for _, curve in runs]
            ok = [h for h in hits if h is not None]
            within.append(f"{med([h[0] for h in ok]) / 1e6:.1f} M, {med([h[1] for h in ok]) / 60:.1f} min"
                          if len(ok) == len(hits) else f"{len(ok)} of {len(hits)} seeds")
        records = [r for r, _ in runs]
        later = [largest_after_first_within(curve, STABILITY_WITHIN_PCT) for _, curve in runs]
        stability = " / ".join("-" if x is None else f"{x:.2f}" for x in later) + " %"
        at_1m = [next((c["suites"] for c in r.get("checkpoints", []) if c["budget_timesteps"] == 1_000_000), {})
                 for r in records]
        lines.append(f"| {label} | {len(runs)} | {med([r['timesteps'] / r['train_wall_s'] for r in records]):.0f} | "
                     f"{' / '.join(within)} | "
                     f"{med([r['validation_best_mean_scenario_gap_pct'] for r in records]):+.2f} % | "
                     + " | ".join([suite_cell(at_1m, n) for n in ("default", "heldout")]
                                  + [suite_cell([r["suites"] for r in records], n)
                                     for n in ("default", "heldout", "test")] + [stability]) + " |")
    return "\n".join(lines)


def _suite_cells(suites: dict[str, Any]) -> list[str]:
    """The table's cells of the default and held-out suites and the test set ('-' where a record has none)."""
    return [f"{suites[s]['gap_mean_time_pct']:+.2f} % / {suites[s]['mean_scenario_gap_pct']:+.2f} % / "
            f"{suites[s]['failed']}" if s in suites else "-" for s in ("default", "heldout", "test")]


def _algo_label(record: dict[str, Any]) -> str:
    """The algorithm, with an ablation's hyperparameter file (a path where --hyperparams gave one).

    The other libraries' records hold their settings as a mapping: their algorithm names them. A run that
    kept the weights' moving average says so (``--average-weights``), and one chosen on other validation sets
    too names them (``--also-validate``).
    """
    hp = record.get("hyperparams")
    own = {name for _, _, name in ALGOS.values()} | set(RECIPE_FILES.values())
    label = str(record["algo"])
    if isinstance(hp, str) and Path(hp).name not in own:
        label += f" ({Path(hp).stem})"
    if record.get("weight_average_decay") is not None:
        label += f" (weight average {record['weight_average_decay']:g})"
    if record.get("settle_within_pct") is not None:
        factors = [f"{what} x{record[key]:g}" for what, key in (("learning rate", "settle_lr_factor"),
                                                                ("entropy", "settle_ent_factor")) if record[key] != 1]
        label += f" ({', '.join(factors)} within {record['settle_within_pct']:g} %)"
    if len(sets := record.get("validation_sets") or []) > 1:  # chosen on more than its own set (--also-validate)
        label += f" (validated on {' + '.join(v['label'] for v in sets)})"
    return label


def _env_label(record: dict[str, Any]) -> str:
    """The env id's version and the config overrides of an ablation."""
    overrides = record.get("config_overrides", {})
    return " ".join([record["env_id"].rsplit("-", 1)[-1], *(f"{k}={v}" for k, v in overrides.items())])


def checkpoint_table(root: Path) -> str:
    """The markdown table of the models kept at each run's step budgets (``--checkpoints``), '' if none."""
    lines = ["| algorithm | env | seed | budget | kept at | wall | validation | "
             "default: gap of mean / mean per-scenario gap / failed | held-out: same | test: same |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in _records(root):
        for ck in r.get("checkpoints", []):
            cells = _suite_cells(ck["suites"])
            lines.append(f"| {_algo_label(r)} | {_env_label(r)} | {r['seed']} | {ck['budget_timesteps']:,} | "
                         f"{ck['best_timesteps']:,} | {ck['wall_s'] / 60:.1f} min | "
                         f"{ck['validation_best_mean_scenario_gap_pct']:+.2f} % | {' | '.join(cells)} |")
    return "\n".join(lines) if len(lines) > 2 else ""


def _final_sets(text: str) -> tuple[str, ...]:
    sets = tuple(s.strip() for s in text.split(",") if s.strip())
    unknown = [s for s in sets if s not in FINAL_SETS]
    if unknown or not sets:
        raise SystemExit(f"--final-sets {text!r}: allowed a comma-separated choice of {', '.join(FINAL_SETS)}")
    return sets


def _checkpoints(text: str) -> tuple[int, ...]:
    try:
        budgets = tuple(int(float(c)) for c in text.split(",") if c.strip())
    except ValueError:
        raise SystemExit(f"--checkpoints {text!r}: allowed comma-separated step budgets (e.g. 1e6,2e6)") from None
    if any(b <= 0 for b in budgets):
        raise SystemExit(f"--checkpoints {text!r}: allowed step budgets > 0")
    return budgets


def add_also_validate(ap: argparse.ArgumentParser) -> None:
    """``--also-validate``, as every script that keeps its models with ``RunKeeper`` takes it."""
    ap.add_argument("--also-validate", type=json.loads, action="append", default=[], metavar="JSON",
                    help="env config overrides of another validation set, joined to the run's own for the choice "
                         "(repeatable; e.g. '{\"vehicles\": \"train-wide\", \"random_follow_vehicle\": true}')")


def main() -> None:
    """Parse the arguments; train a seed or print the table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--algo", choices=sorted(ALGOS), default="ppo")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--minutes", type=float, default=10.0,
                    help="wall-time budget of the training (default 10; inf: none, --timesteps decides)")
    ap.add_argument("--timesteps", type=float, default=None,
                    help="timesteps of the run in place of the hyperparameter file's n_timesteps (e.g. 15e6)")
    ap.add_argument("--eval-every", type=int, default=200_000,
                    help="timesteps between validation runs (default 200k; 100k up to 0.10.0)")
    ap.add_argument("--out", type=Path, default=Path("out/from_scratch"))
    ap.add_argument("--config", type=json.loads, default=None,
                    help='overrides of the env defaults as JSON, for ablations (e.g. \'{"throttle_levels": 2}\')')
    ap.add_argument("--hyperparams", type=Path, default=None,
                    help="an RL-Zoo-format file with the env id's entry, for ablations (default: the algorithm's own)")
    ap.add_argument("--select-on", choices=SELECT_ON, default="mean_time",
                    help="the validation figure that picks the best model (default: the mean time, as every "
                         "earlier run chose; mean_scenario_gap: as tcenv train chooses; reached_then_gap: the "
                         "most targets reached, then the lowest mean per-scenario gap, as the shipped model)")
    ap.add_argument("--env-id", default=None,
                    help="train on this id, with its entry of the hyperparameter file (default: the algorithm's id)")
    ap.add_argument("--native", action="store_true",
                    help="the native vector env (one batched simulator) in place of make_vec_env's DummyVecEnv")
    ap.add_argument("--final-sets", default=",".join(FINAL_SETS),
                    help="the sets the kept model runs at the end, comma-separated (default: all of "
                         f"{','.join(FINAL_SETS)}; the test set's oracle took 475 s to search once here)")
    ap.add_argument("--checkpoints", default=",".join(f"{c:g}" for c in CHECKPOINTS),
                    help="step budgets, comma-separated (default 1e6; '' for none): the model kept by each runs the "
                         "final sets at the end too, as a run of that budget would have kept it")
    ap.add_argument("--average-weights", type=float, default=None, metavar="DECAY",
                    help="validate and keep the moving average of the policy's weights, DECAY per PPO update "
                         "(e.g. 0.95; agents.rl.weight_average), in place of the live weights")
    ap.add_argument("--settle-lr", type=float, default=None, metavar="FACTOR",
                    help="once a validation figure first gets within 2 %% of the oracle, every later update takes "
                         "FACTOR of the learning rate (e.g. 0.3; agents.rl.settle)")
    ap.add_argument("--settle-ent", type=float, default=None, metavar="FACTOR",
                    help="once a validation figure first gets within 2 %% of the oracle, every later update takes "
                         "FACTOR of the entropy coefficient (e.g. 0: no entropy bonus from then on; with --settle-lr "
                         "both; ppo and ppo_mask)")
    add_also_validate(ap)
    ap.add_argument("--name", default=None, help="run directory name (default: sb3-ppo-seed<seed>)")
    ap.add_argument("--table", type=Path, default=None, help="print the table of the runs under this directory")
    ap.add_argument("--plot", type=Path, default=None, help="with --table: also plot the learning curves here")
    ap.add_argument("--evaluate-cleanrl", type=Path, default=None,
                    help="evaluate a scripts/cleanrl_ppo.py run directory and write its record.json")
    ap.add_argument("--validate", type=Path, nargs="+", default=None,
                    help="run directories whose best models run the validation set of v1 with --config's overrides")
    ap.add_argument("--on", choices=SETS, default="validation",
                    help="with --validate: the scenarios (models are chosen on validation; the suites and the test set "
                         "diagnose)")
    ap.add_argument("--lockup-within", type=float, default=None, metavar="KMH",
                    help="with --validate: also the models with the lock-up commanded within KMH of the target")
    ap.add_argument("--worst", type=int, default=None,
                    help="with --validate: each run's per-scenario gaps by the oracle's time, and its N worst")
    ap.add_argument("--budget", type=float, default=None, metavar="STEPS",
                    help="with --validate: the models the runs had kept by STEPS (one of their --checkpoints)")
    args = ap.parse_args()
    if args.validate is not None:
        print(f"| run | {args.on} mean time s (oracle) | gap of mean / mean per-scenario gap / failed |\n|---|---|---|")
        details = []
        variants = [None] if args.lockup_within is None else [None, args.lockup_within]
        for run in args.validate:
            for within in variants:
                scenarios, t, oracle = best_model_times(run, args.config, args.on, within,
                                                        None if args.budget is None else int(args.budget))
                f = figures(scenarios, t, oracle)
                label = f"{run}" if args.budget is None else f"{run} (kept by {args.budget / 1e6:g} M steps)"
                label += "" if within is None else f" + lock-up within {within:g} km/h"
                print(f"| {label} | {f['mean_time_s']:.3f} ({f['oracle_mean_time_s']:.3f}) | "
                      f"{f['gap_mean_time_pct']:+.2f} % / {f['mean_scenario_gap_pct']:+.2f} % / {f['failed']} |")
                if args.worst is not None:
                    details.append(f"\n{label}:\n\n{breakdown(scenarios, t, oracle, args.worst)}")
        print("\n".join(details))
        return
    if args.table is not None:
        print(table(args.table))
        if at_budgets := checkpoint_table(args.table):
            print(f"\nThe models kept by each step budget:\n\n{at_budgets}")
        print(f"\nMedians over the seeds:\n\n{summary(args.table)}")
        if args.plot is not None:
            plot(args.table, args.plot)
        return
    if args.evaluate_cleanrl is not None:
        print(json.dumps(evaluate_cleanrl(args.evaluate_cleanrl), indent=2))
        return
    rec = train(args.algo, args.seed, args.minutes, args.eval_every,
                args.out / (args.name or f"sb3-{args.algo}-seed{args.seed}"), args.config, args.hyperparams,
                args.select_on, None if args.timesteps is None else int(args.timesteps), args.env_id, args.native,
                _final_sets(args.final_sets), _checkpoints(args.checkpoints), args.average_weights,
                None if args.settle_lr is None and args.settle_ent is None
                else (1.0 if args.settle_lr is None else args.settle_lr,
                      1.0 if args.settle_ent is None else args.settle_ent), tuple(args.also_validate))
    print(json.dumps(rec, indent=2))


if __name__ == "__main__":
    main()
