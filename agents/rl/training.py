"""Reproducible PPO training on a ``tcenv/Acceleration-v<N>`` id (Stable-Baselines3).

``train(run_dir, ...)``: the native vector env (one batched simulator for all envs) of the env id that
the hyperparameter file names, with that version's defaults under the file's ``env_kwargs.config``;
``VecNormalize`` (statistics saved with the model); a deterministic evaluation every ``eval_freq``
steps on a fixed evaluation set (by default the validation set of ``agents.rl.validation``: randomised
scenarios of the training distribution, never the default or held-out suite), the best model kept
(``evaluations.npz``); checkpoints that ``resume=True`` continues from; TensorBoard logs; a progress bar
and seeds. Artifacts in ``run_dir``: ``model.zip``, ``vecnormalize.pkl``, ``metadata.json``,
``learning_curve.png``.
"""

from __future__ import annotations

import ast
import contextlib
import json
import platform
import re
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.gaps import gaps
from agents.rl.defaults import CHECKPOINT_FREQ, EVAL_FREQ, EVAL_SUITE, VALIDATION
from agents.rl.ppo import normalise_observation
from agents.rl.sb3_vec_env import NativeVecEnv
from agents.rl.validation import VALIDATION_SEED, VALIDATION_SIZE, validation_scenarios
from tcenv import __version__
from tcenv.config.driveline import DrivelineConfig
from tcenv.config.scenario import Scenario
from tcenv.config.suites import Suite, load_suite
from tcenv.envs import config as env_configs
from tcenv.envs.config import EnvConfig
from tcenv.envs.observation import OBSERVATIONS
from tcenv.envs.registration import env_version

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
HYPERPARAMS = HYPERPARAMS_DIR / "ppo_v1.yml"  # the shipped v1 policy's (the default of `tcenv train`)
HYPERPARAMS_V0 = HYPERPARAMS_DIR / "ppo.yml"  # the shipped v0 policy's, kept to reproduce it
PPO_KEYS = ("n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "learning_rate", "ent_coef", "clip_range",
            "vf_coef", "max_grad_norm")
PRETRAIN_KEYS = ("pretrain_teacher", "pretrain_teacher_options", "pretrain_scenarios", "pretrain_epochs",
                 "pretrain_dagger_rounds", "pretrain_dagger_epochs")


def load_hyperparams(path: str | Path | None = None, env_id: str | None = None) -> dict[str, Any]:
    """The hyperparameters of ``env_id`` from an RL-Zoo-format YAML file, with its string fields parsed.

    Without ``env_id``, the file's one ``tcenv/Acceleration-v<N>`` entry; ``hp["env_id"]`` names it.
    """
    p = Path(path) if path is not None else HYPERPARAMS
    data = yaml.safe_load(p.read_text())
    if env_id is None:
        ids = [k for k in data if re.fullmatch(r"tcenv/Acceleration-v\d+", str(k))]
        if len(ids) != 1:
            raise ValueError(f"{p}: needs exactly one tcenv/Acceleration-v<N> entry, has {ids}")
        env_id = ids[0]
    if env_id not in data:
        raise ValueError(f"{p}: no entry for {env_id!r} (entries: {sorted(data)})")
    hp = dict(data[env_id])
    known = {"n_envs", "n_timesteps", "policy", "normalize", "policy_kwargs", "env_kwargs", *PPO_KEYS}
    unknown = set(hp) - known
    if unknown:
        raise ValueError(f"{p}: unknown hyperparameter(s) {sorted(unknown)}; allowed {sorted(known)}")
    norm = hp.get("normalize", False)
    hp["normalize"] = ast.literal_eval(norm) if isinstance(norm, str) else norm
    extra = data.get("tcenv") or {}
    allowed_extra = {"relative_gear", *PRETRAIN_KEYS, "critic_warmup_steps"}
    unknown_extra = set(extra) - allowed_extra
    if unknown_extra:
        raise ValueError(f"{p}: unknown tcenv setting(s) {sorted(unknown_extra)}; allowed {sorted(allowed_extra)}")
    hp["relative_gear"] = bool(extra.get("relative_gear", False))
    hp["pretrain"] = {k: extra[k] for k in PRETRAIN_KEYS if k in extra}
    hp["critic_warmup_steps"] = int(extra.get("critic_warmup_steps", 0))
    for key in ("learning_rate", "clip_range"):
        if isinstance(hp.get(key), str):
            hp[key] = _linear_schedule(hp[key], key)
    pk = hp.get("policy_kwargs", "dict()")
    hp["policy_kwargs"] = _parse_dict_call(pk) if isinstance(pk, str) else (pk or {})
    hp["env_id"] = env_id
    return hp


def _linear_schedule(text: str, key: str) -> Callable[[float], float]:
    """RL Zoo's ``lin_<value>``: from ``value`` down to 0 over the run (SB3 passes the progress left, 1 -> 0)."""
    if not text.startswith("lin_"):
        raise ValueError(f"{key} = {text!r}: allowed a number or 'lin_<number>'")
    try:
        start = float(text[4:])
    except ValueError:
        raise ValueError(f"{key} = {text!r}: allowed a number or 'lin_<number>'") from None

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * start

    return schedule


def _parse_dict_call(text: str) -> dict[str, Any]:
    """``dict(a=1, b=dict(c=[2]))`` -> a dict, without eval: only dict() calls and literals."""
    tree = ast.parse(text, mode="eval").body

    def conv(node: ast.AST) -> Any:
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args:
            return {kw.arg: conv(kw.value) for kw in node.keywords}
        return ast.literal_eval(node)

    out = conv(tree)
    if not isinstance(out, dict):
        raise ValueError(f"policy_kwargs must be dict(...), got {text!r}")
    return out


def library_versions() -> dict[str, str]:
    """Versions of Python, numpy, gymnasium, stable_baselines3, torch, numba and tcenv, for the run metadata.

    Also torch's CPU kernels (``torch_cpu_capability``: ``"AVX2"``, ``"AVX512"``, ...), which torch picks for the
    machine it runs on: the same seed and versions train another policy where they differ (docs/results.md,
    0.29.0), and ``ATEN_CPU_CAPABILITY`` set to the recorded value gives the recorded run back
    (docs/interop.md).
    """
    import gymnasium
    import numba
    import stable_baselines3
    import torch

    return {"python": platform.python_version(), "numpy": np.__version__, "gymnasium": gymnasium.__version__,
            "stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__, "numba": numba.__version__,
            "tcenv": __version__, "torch_cpu_capability": torch.backends.cpu.get_cpu_capability()}


def evaluation_scenarios(eval_suite: str, env_config: EnvConfig) -> list[Scenario]:
    """The fixed evaluation set: ``"validation"`` (drawn from ``env_config``'s training distribution) or a suite."""
    if eval_suite == VALIDATION:
        return validation_scenarios(env_config)
    return list(load_suite(eval_suite).scenarios)


def evaluate_on_suite(model: Any, obs_rms: Any, env_config: EnvConfig, scenarios: str | list[Scenario],
                      clip_obs: float = 10.0, relative_gear: bool = False) -> tuple[float, np.ndarray, np.ndarray]:
    """Deterministic run of ``model`` on every scenario of a suite (a name) or of a list.

    Returns:
        (mean time with failures as the time limit, times (NaN = not reached), reached).
    """
    from agents.rl.ppo import PPOPolicy
    from tcenv.sim.run import accelerate

    pol = PPOPolicy.from_model(model, obs_rms, env_config, {"clip_obs": clip_obs, "relative_gear": relative_gear})
    chosen = evaluation_scenarios(scenarios, env_config) if isinstance(scenarios, str) else scenarios
    res = accelerate(pol, chosen, preset=env_config.preset, substep_s=env_config.substep_s,
                     protections=env_config.sim_protections, integrator=env_config.integrator)
    limits = np.array([s.time_limit_s for s in chosen])
    times = np.where(res.reached, res.target_time, limits)
    return float(np.mean(times)), res.target_time, res.reached


#: scenarios the oracle searches side by side per call: its searches of 128 uncached scenarios at once took
#: over 24 GB (0.7.0); a search's result does not depend on the others in its batch
ORACLE_CHUNK = 16


def oracle_times(scenarios: list[Scenario], env_config: EnvConfig,
                 vehicle: DrivelineConfig | None = None) -> np.ndarray:
    """The oracle's time per scenario under the env's rules (the time limit where it fails); cached on disk.

    ``vehicle``: the vehicle that drives them (default the env's preset).
    """
    from agents.search.oracle import OraclePolicy
    from tcenv.sim.run import accelerate

    times = []
    for i in range(0, len(scenarios), ORACLE_CHUNK):
        chunk = scenarios[i:i + ORACLE_CHUNK]
        res = accelerate(OraclePolicy(progress=False), chunk,
                         preset=vehicle if vehicle is not None else env_config.preset,
                         substep_s=env_config.substep_s, protections=env_config.sim_protections,
                         integrator=env_config.integrator)
        times.append(np.where(res.reached, res.target_time, np.array([s.time_limit_s for s in chunk])))
    return np.concatenate(times) if times else np.zeros(0)


def _latest_checkpoint(ckpt_dir: Path) -> tuple[Path, Path, int] | None:
    best = None
    for z in ckpt_dir.glob("rl_model_*_steps.zip"):
        m = re.match(r"rl_model_(\d+)_steps\.zip", z.name)
        if m:
            steps = int(m.group(1))
            vn = ckpt_dir / f"rl_model_vecnormalize_{steps}_steps.pkl"
            if vn.is_file() and (best is None or steps > best[2]):
                best = (z, vn, steps)
    return best


def _pretrain(model: Any, env: Any, pre: dict[str, Any], env_config: EnvConfig, seed: int, run: Path) -> None:
    """Behaviour clone of the teacher, then DAgger rounds (``agents.rl.pretrain``); writes ``pretrain.json``."""
    from stable_baselines3.common.running_mean_std import RunningMeanStd

    from agents.rl.pretrain import Demonstrator, behaviour_clone

    t0 = time.perf_counter()
    demo = Demonstrator(pre["pretrain_teacher"], env_config, int(pre.get("pretrain_scenarios", 256)), seed,
                        pre.get("pretrain_teacher_options"))
    obs, acts = demo.rollout()
    teacher_s = time.perf_counter() - t0
    teacher_times = demo.times_s.copy()
    # start VecNormalize from the demonstrations' statistics so the clone sees what PPO will see
    rms = env.obs_rms
    assert isinstance(rms, RunningMeanStd)
    rms.mean = obs.mean(axis=0).astype(np.float64)
    rms.var = obs.var(axis=0).astype(np.float64)
    rms.count = float(len(obs))

    def normalise(o: np.ndarray) -> np.ndarray:
        return normalise_observation(o, rms, env.clip_obs, env.epsilon)

    def student(o: np.ndarray) -> np.ndarray:
        return model.predict(normalise(o).astype(np.float32), deterministic=True)[0]

    relative_lockup = env_config.lockup_action == "relative"
    losses = behaviour_clone(model, normalise(obs), acts, epochs=int(pre.get("pretrain_epochs", 30)), seed=seed,
                             relative_lockup=relative_lockup)
    rounds = []
    for r in range(int(pre.get("pretrain_dagger_rounds", 0))):
        o_new, a_new = demo.rollout(student)
        rounds.append(_gap_record(demo.times_s, teacher_times, len(o_new)))
        obs, acts = np.concatenate([obs, o_new]), np.concatenate([acts, a_new])
        losses += behaviour_clone(model, normalise(obs), acts, epochs=int(pre.get("pretrain_dagger_epochs", 10)),
                                  seed=seed + r + 1, relative_lockup=relative_lockup)
    demo.rollout(student)
    record = {"teacher": pre["pretrain_teacher"], "scenarios": len(demo.scenarios), "samples": len(obs),
              "teacher_samples": int(rms.count),
              "teacher_wall_time_s": teacher_s, "wall_time_s": time.perf_counter() - t0, "loss": losses,
              "dagger_rounds": rounds, "clone": _gap_record(demo.times_s, teacher_times, 0)}
    (run / "pretrain.json").write_text(json.dumps(record, indent=2))


def _gap_record(times: np.ndarray, teacher: np.ndarray, samples: int) -> dict[str, float]:
    """The student's times against the teacher's on the demonstration scenarios both reached."""
    both = np.isfinite(times) & np.isfinite(teacher)
    return {"samples": float(samples), "reached": float(np.mean(np.isfinite(times))),
            "teacher_reached": float(np.mean(np.isfinite(teacher))),
            "mean_time_ratio": float(np.mean(times[both]) / np.mean(teacher[both])) if np.any(both) else float("nan")}


@contextlib.contextmanager
def _frozen_actor(model: Any) -> Iterator[None]:
    """Train only the value function of an SB3 PPO ``model`` inside the block (policy layers frozen)."""
    pol = model.policy
    actor = [p for m in (pol.mlp_extractor.policy_net, pol.action_net) for p in m.parameters()]
    for p in actor:
        p.requires_grad_(False)
    try:
        yield
    finally:
        for p in actor:
            p.requires_grad_(True)


def train(run_dir: str | Path, timesteps: int | None = None, hyperparams: str | Path | None = None, seed: int = 0,
          resume: bool = False, eval_suite: str = EVAL_SUITE, eval_freq: int = EVAL_FREQ,
          checkpoint_freq: int = CHECKPOINT_FREQ,
          progress_bar: bool = True, n_envs: int | None = None, verbose: int = 0,
          select_on: str = "mean_scenario_gap") -> dict[str, Any]:
    """Train (or resume) a PPO policy; returns the metadata written to ``run_dir/metadata.json``.

    ``select_on``: the figure on the evaluation set by which the shipped model is chosen,
    ``"mean_scenario_gap"`` (the mean of the per-scenario gaps to the oracle, which runs once on the set
    and is cached) or ``"mean_time"`` (no oracle needed).
    """
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    t_start = time.perf_counter()
    run = Path(run_dir)
    run.mkdir(parents=True, exist_ok=True)
    if select_on not in ("mean_scenario_gap", "mean_time"):
        raise ValueError(f"select_on = {select_on!r}: allowed 'mean_scenario_gap' or 'mean_time'")
    hp = load_hyperparams(hyperparams)
    env_id = str(hp["env_id"])
    version = env_version(env_id)
    total = int(timesteps if timesteps is not None else hp["n_timesteps"])
    env_config = env_configs.env_config((hp.get("env_kwargs") or {}).get("config", {}), version)
    n = int(n_envs or hp.get("n_envs", 8))
    norm = hp["normalize"] if isinstance(hp["normalize"], dict) else {"norm_obs": bool(hp["normalize"]),
                                                                      "norm_reward": False}
    set_random_seed(seed)
    relative = bool(hp.get("relative_gear", False))
    if relative:  # the env's own relative gear actions (recorded in the model's env_config)
        env_config = env_config.replace(gear_action="relative")
    venv = NativeVecEnv(n, config=env_config, relative_gear=relative, version=version)
    venv.seed(seed)
    ckpt_dir = run / "checkpoints"
    latest = _latest_checkpoint(ckpt_dir) if resume else None
    if resume and latest is None:
        raise FileNotFoundError(f"--resume: no checkpoint with VecNormalize statistics in {ckpt_dir}")
    pretrained = bool((hp.get("pretrain") or {}).get("pretrain_teacher"))
    if latest is not None:
        env = VecNormalize.load(str(latest[1]), venv)
        env.training = not pretrained
        model = PPO.load(latest[0], env=env, device="cpu", tensorboard_log=str(run / "tb"))
    else:
        env = VecNormalize(venv, gamma=hp.get("gamma", 0.99), **norm)
        kwargs = {k: hp[k] for k in PPO_KEYS if k in hp}
        model = PPO(hp.get("policy", "MlpPolicy"), env, seed=seed, device="cpu", verbose=verbose,
                    policy_kwargs=hp["policy_kwargs"], tensorboard_log=str(run / "tb"), **kwargs)
        pre = hp.get("pretrain") or {}
        if pre.get("pretrain_teacher"):
            if not relative:
                raise ValueError("pretraining records relative gear actions: set tcenv.relative_gear: true")
            _pretrain(model, env, pre, env_config, seed, run)
            # the clone was fitted to the demonstrations' observation statistics: keep them, or the running
            # statistics of PPO's own rollouts drift and shift every input of the clone under it
            env.training = False
            # kept beside the shipped model, so that what PPO adds to it can be measured
            model.save(run / "warm_start_model.zip")
            env.save(str(run / "warm_start_vecnormalize.pkl"))

    scenarios = evaluation_scenarios(eval_suite, env_config)
    oracle = oracle_times(scenarios, env_config) if select_on == "mean_scenario_gap" else None
    evals_path = run / "evaluations.npz"
    history: dict[str, list[float]] = {"timesteps": [], "mean_time_s": [], "reached": [],
                                       "gap_mean_time_pct": [], "mean_scenario_gap_pct": []}
    if resume and evals_path.is_file():
        old = np.load(evals_path)
        history = {k: list(old[k]) if k in old else [np.nan] * len(old["timesteps"]) for k in history}

    class SuiteEval(BaseCallback):
        """Every ``eval_freq`` steps: deterministic run on the fixed evaluation suite; keeps the best model."""

        def __init__(self) -> None:
            super().__init__()
            # nan-safe: a run resumed from before 0.5.0 has no gap figures for its early evaluations
            self.best = float(np.nanmin(history[self.key()])) if np.any(np.isfinite(history[self.key()])) \
                else np.inf
            self.next_eval = (self.num_timesteps_start() // eval_freq + 1) * eval_freq

        @staticmethod
        def key() -> str:
            return "mean_time_s" if oracle is None else "mean_scenario_gap_pct"

        @staticmethod
        def num_timesteps_start() -> int:
            return int(model.num_timesteps)

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_eval:
                self.next_eval += eval_freq
                self.evaluate()
            return True

        def evaluate(self, log: bool = True) -> None:
            mean, t, reached = evaluate_on_suite(self.model, env.obs_rms, env_config, scenarios, env.clip_obs,
                                                 relative)
            times = np.where(reached, t, [s.time_limit_s for s in scenarios])
            figures = gaps(times, oracle) if oracle is not None else {"gap_mean_time_pct": np.nan,
                                                                       "mean_scenario_gap_pct": np.nan}
            history["timesteps"].append(float(self.num_timesteps))
            history["mean_time_s"].append(mean)
            history["reached"].append(float(np.sum(reached)))
            history["gap_mean_time_pct"].append(figures["gap_mean_time_pct"])
            history["mean_scenario_gap_pct"].append(figures["mean_scenario_gap_pct"])
            score = history[self.key()][-1]
            np.savez(evals_path, **{k: np.array(v) for k, v in history.items()})  # type: ignore[arg-type]
            if log:
                self.logger.record("eval/mean_acceleration_time_s", mean)
                if oracle is not None:
                    self.logger.record("eval/mean_scenario_gap_pct", score)
            if score < self.best:
                self.best = score
                self.model.save(run / "best_model.zip")
                env.save(str(run / "best_vecnormalize.pkl"))

    evaluator = SuiteEval()
    callbacks = CallbackList([
        CheckpointCallback(save_freq=max(checkpoint_freq // n, 1), save_path=str(ckpt_dir), save_vecnormalize=True),
        evaluator,
    ])
    t_learn = time.perf_counter()
    fresh = latest is None
    if fresh:
        # the warm start is a candidate too: PPO has to beat it on the evaluation suite to be shipped
        evaluator.model, evaluator.num_timesteps = model, 0
        evaluator.evaluate(log=False)
        warmup = min(int(hp["critic_warmup_steps"]), total)
        if warmup:
            # a fresh critic's advantages are noise; fitted first, they do not pull the clone off course
            with _frozen_actor(model):
                model.learn(total_timesteps=warmup, callback=callbacks.callbacks[0], progress_bar=False,
                            reset_num_timesteps=True, tb_log_name="ppo")
            fresh = False
    remaining = max(total - int(model.num_timesteps), 0)
    if remaining:
        model.learn(total_timesteps=remaining, callback=callbacks, progress_bar=progress_bar,
                    reset_num_timesteps=fresh, tb_log_name="ppo")
    learn_wall = time.perf_counter() - t_learn
    wall = time.perf_counter() - t_start
    evaluator.model = model
    evaluator.num_timesteps = model.num_timesteps
    evaluator.evaluate(log=model.num_timesteps > 0)  # SB3's logger exists once learn() has run
    # ship the best evaluated model (on the evaluation suite, which is not the held-out suite)
    best_zip, best_vn = run / "best_model.zip", run / "best_vecnormalize.pkl"
    if best_zip.is_file() and best_vn.is_file():
        final = PPO.load(best_zip, device="cpu")
        final.save(run / "model.zip")
        (run / "vecnormalize.pkl").write_bytes(best_vn.read_bytes())
    else:
        model.save(run / "model.zip")
        env.save(str(run / "vecnormalize.pkl"))
    best_index = int(np.nanargmin(history[evaluator.key()]))
    prev = json.loads((run / "metadata.json").read_text()) if (resume and (run / "metadata.json").is_file()) else {}
    meta = {
        "tcenv_version": __version__, "env_id": env_id, "env_config": env_config.to_mapping(),
        "observation_size": len(OBSERVATIONS[env_config.observation_features]),
        "training": ("domain randomisation over env_config's random_* ranges" if env_config.randomize
                     else f"suite {env_config.suite}"), "evaluation_suite": eval_suite,
        "timesteps": int(model.num_timesteps), "seed": seed, "n_envs": n, "hyperparameters": str(hyperparams or
                                                                                                  HYPERPARAMS.name),
        "libraries": library_versions(), "wall_time_s": wall + float(prev.get("wall_time_s", 0.0)),
        "learn_wall_time_s": learn_wall + float(prev.get("learn_wall_time_s", 0.0)),
        "clip_obs": float(env.clip_obs), "relative_gear": relative, "selected_on": evaluator.key(),
        "best_eval_mean_time_s": float(history["mean_time_s"][best_index]),
        # the timestep of the evaluation whose weights are shipped (0: the warm start itself)
        "best_eval_timesteps": float(history["timesteps"][best_index]),
        "evaluations": {k: [float(x) for x in v] for k, v in history.items()},
        "evaluation_set": {"name": eval_suite, "scenarios": len(scenarios),
                           **({"seed": VALIDATION_SEED, "size": VALIDATION_SIZE} if eval_suite == VALIDATION else {}),
                           "oracle_mean_time_s": None if oracle is None else float(np.mean(oracle))},
    }
    (run / "metadata.json").write_text(json.dumps(meta, indent=2))
    return meta


def reference_times(eval_suite: str, env_config: EnvConfig) -> dict[str, float]:
    """Mean times (failures as the time limit) of the oracle and the best rule-based policy on the evaluation set.

    Under the env's rules (its protections), as the trained model is evaluated.
    """
    from agents.benchmark import run_benchmark
    from agents.registry import RULE_BASED

    scenarios = evaluation_scenarios(eval_suite, env_config)
    suite = Suite(name=eval_suite, version="-", description=f"the evaluation set {eval_suite}",
                  preset=env_config.preset, scenarios=tuple(scenarios))
    rule = list(RULE_BASED)
    res = run_benchmark(suite, [*rule, "oracle"], protections=env_config.sim_protections)
    summary = {r["policy"]: r["mean_time_s"] for r in res.summary()}
    best = min(rule, key=lambda p: summary[p])
    return {"oracle": summary["oracle"], f"best rule-based ({best})": summary[best]}
