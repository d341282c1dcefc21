"""From-scratch SB3 PPO on ``tcenv/Acceleration-v1``, as a user trains it; gaps to the oracle.

    python scripts/from_scratch.py --seed 0 [--minutes 10] [--out out/from_scratch]
    python scripts/from_scratch.py --table out/from_scratch     # the markdown table of finished runs

No teacher, no demonstrations, no warm start: Stable-Baselines3 PPO with the hyperparameters of
``agents/rl/hyperparams/from_scratch.yml`` (RL Zoo format, under the env id) on ``make_vec_env`` of the
registered id with its defaults. Every ``--eval-every`` timesteps the deterministic policy runs a fixed
validation set of randomised scenarios drawn from the training distribution (seed ``VALIDATION_SEED``);
the best model on it is kept. That model then runs the default and the held-out suites once, under
the same TCU protections as the env, beside the oracle; both gap figures are reported (the gap of the
mean time and the mean of the per-scenario gaps, failures counted at the scenario's time limit).
Wall time counts everything: numba compilation, training and evaluations.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

ENV_ID = "tcenv/Acceleration-v1"
VALIDATION_SEED = 2026
VALIDATION_SIZE = 32
HYPERPARAMS = Path(__file__).resolve().parents[1] / "agents" / "rl" / "hyperparams" / "from_scratch.yml"


def _policy(model: Any, obs_rms: Any, env_config: Any) -> Any:
    from agents.rl.ppo import PPOPolicy

    return PPOPolicy.from_model(model, obs_rms, env_config, {"clip_obs": 10.0})


def _times(model: Any, obs_rms: Any, env_config: Any, scenarios: list[Any]) -> np.ndarray:
    """Time to target per scenario (the time limit where not reached), under the env's protections."""
    from tcenv.sim.run import accelerate

    res = accelerate(_policy(model, obs_rms, env_config), scenarios, preset=env_config.preset,
                     substep_s=env_config.substep_s, protections=env_config.protections)
    limits = np.array([s.time_limit_s for s in scenarios])
    return np.where(res.reached, res.target_time, limits)


def _gaps(times: np.ndarray, oracle: np.ndarray) -> dict[str, float]:
    return {"mean_time_s": float(times.mean()), "gap_mean_time_pct": float(100 * (times.mean() / oracle.mean() - 1)),
            "mean_scenario_gap_pct": float(100 * np.mean(times / oracle - 1))}


def train(seed: int, minutes: float, eval_every: int, out: Path) -> dict[str, Any]:
    """Train one seed; returns (and writes) its record."""
    t_start = time.perf_counter()
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    import tcenv  # noqa: F401  (registers the ids)
    from agents.benchmark import run_benchmark
    from agents.rl.training import load_hyperparams
    from tcenv.config.suites import load_suite

    hp = load_hyperparams(HYPERPARAMS, ENV_ID)
    env_config = gym.make(ENV_ID).unwrapped.config
    core = gym.make(ENV_ID).unwrapped.core
    rng = np.random.default_rng(VALIDATION_SEED)
    validation = [core.pick_scenario(rng, None) for _ in range(VALIDATION_SIZE)]
    venv = make_vec_env(ENV_ID, n_envs=int(hp["n_envs"]), seed=seed)
    venv = VecNormalize(venv, **hp["normalize"]) if hp["normalize"] else venv
    kwargs = {k: hp[k] for k in ("n_steps", "batch_size", "gamma", "n_epochs", "gae_lambda", "learning_rate",
                                 "ent_coef", "clip_range", "vf_coef", "max_grad_norm") if k in hp}
    model = PPO(hp["policy"], venv, seed=seed, verbose=0, policy_kwargs=hp["policy_kwargs"], device="cpu", **kwargs)
    out.mkdir(parents=True, exist_ok=True)
    curve: list[dict[str, float]] = []
    best: dict[str, Any] = {"time": np.inf}
    deadline = t_start + 60.0 * minutes

    class Validate(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_eval = eval_every

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_eval or time.perf_counter() > deadline:
                self.next_eval += eval_every
                obs_rms = venv.obs_rms if isinstance(venv, VecNormalize) else None
                t = _times(self.model, obs_rms, env_config, validation)
                row = {"timesteps": self.num_timesteps, "wall_s": time.perf_counter() - t_start,
                       "validation_mean_time_s": float(t.mean()),
                       "validation_reached": int(np.sum(t < np.array([s.time_limit_s for s in validation])))}
                curve.append(row)
                print(json.dumps(row), flush=True)
                if t.mean() < best["time"]:
                    best.update(time=float(t.mean()), timesteps=self.num_timesteps)
                    self.model.save(out / "best_model.zip")
                    if isinstance(venv, VecNormalize):
                        venv.save(str(out / "vecnormalize.pkl"))
            return time.perf_counter() < deadline

    model.learn(total_timesteps=int(hp["n_timesteps"]), callback=Validate())
    trained_s = time.perf_counter() - t_start
    best_model = PPO.load(out / "best_model.zip", device="cpu")
    obs_rms = VecNormalize.load(str(out / "vecnormalize.pkl"), venv).obs_rms if hp["normalize"] else None
    suites: dict[str, Any] = {}
    for name in ("default", "heldout"):
        suite = load_suite(name)
        oracle_res = run_benchmark(suite, ["oracle"], protections=env_config.protections)
        oracle = np.array([oracle_res.time("oracle", s.name) or s.time_limit_s for s in suite.scenarios])
        t = _times(best_model, obs_rms, env_config, list(suite.scenarios))
        limits = np.array([s.time_limit_s for s in suite.scenarios])
        suites[name] = {**_gaps(t, oracle), "failed": int(np.sum(t >= limits)),
                        "oracle_mean_time_s": float(oracle.mean())}
    # the oracle on the validation set, for scale (cached after the first run: the set is fixed)
    from agents.search.oracle import OraclePolicy
    from tcenv.sim.run import accelerate

    oracle_val = accelerate(OraclePolicy(), validation, preset=env_config.preset, substep_s=env_config.substep_s,
                            protections=env_config.protections)
    val_limits = np.array([s.time_limit_s for s in validation])
    val_oracle = np.where(oracle_val.reached, oracle_val.target_time, val_limits)
    record = {"algo": "sb3-ppo", "env_id": ENV_ID, "seed": seed, "timesteps": model.num_timesteps,
              "best_timesteps": best.get("timesteps"), "train_wall_s": trained_s,
              "total_wall_s": time.perf_counter() - t_start, "validation_seed": VALIDATION_SEED,
              "validation_best_mean_time_s": best["time"], "validation_oracle_mean_time_s": float(val_oracle.mean()),
              "suites": suites}
    (out / "record.json").write_text(json.dumps(record, indent=2))
    with (out / "learning_curve.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(curve[0]))
        w.writeheader()
        w.writerows(curve)
    return record


def table(root: Path) -> str:
    """The markdown table of every ``record.json`` under ``root``."""
    lines = ["| algorithm | seed | timesteps | wall (all) | default: gap of mean / mean per-scenario gap / failed | "
             "held-out: same |", "|---|---|---|---|---|---|"]
    for p in sorted(root.glob("*/record.json")):
        r = json.loads(p.read_text())
        cells = [f"{r['suites'][s]['gap_mean_time_pct']:+.2f} % / {r['suites'][s]['mean_scenario_gap_pct']:+.2f} % / "
                 f"{r['suites'][s]['failed']}" for s in ("default", "heldout")]
        lines.append(f"| {r['algo']} | {r['seed']} | {r['timesteps']:,} | {r['total_wall_s'] / 60:.1f} min | "
                     f"{cells[0]} | {cells[1]} |")
    return "\n".join(lines)


def main() -> None:
    """Parse the arguments; train a seed or print the table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--minutes", type=float, default=10.0, help="wall-time budget of the training (default 10)")
    ap.add_argument("--eval-every", type=int, default=100_000, help="timesteps between validation runs")
    ap.add_argument("--out", type=Path, default=Path("out/from_scratch"))
    ap.add_argument("--table", type=Path, default=None, help="print the table of the runs under this directory")
    args = ap.parse_args()
    if args.table is not None:
        print(table(args.table))
        return
    rec = train(args.seed, args.minutes, args.eval_every, args.out / f"sb3-ppo-seed{args.seed}")
    print(json.dumps(rec, indent=2))


if __name__ == "__main__":
    main()
