"""Training throughput: SB3 PPO with the recipe's hyperparameters, steps/s and where the time goes.

    python scripts/bench_training.py [--env-id tcenv/Acceleration-v3] [--seconds 60] [--variants dummy,native]
    python scripts/bench_training.py --variants native --torch-threads default,1   # torch's threads (0.17.0)
    python scripts/bench_training.py --variants native --hyperparams recipe,agents/rl/hyperparams/ablations/FILE.yml

Each variant trains for ``--seconds`` of wall time from a fresh model (numba warm, compiled before the
clock starts) and reports its steps/s and the share of the time spent in PPO's update (``PPO.train``) and
in collecting the rollouts (the rest: env steps, policy forward passes, the buffer). Variants:
``dummy``: ``make_vec_env`` (SB3's ``DummyVecEnv`` of single envs, each behind a ``Monitor``), as RL Zoo and
``scripts/from_scratch.py`` build it; ``native``: ``agents.rl.sb3_vec_env.NativeVecEnv`` (one batched
simulator for all envs) behind ``VecMonitor``. Both with the RL Zoo file's ``n_envs``, ``n_steps``,
``batch_size``, the rest of its entry, and ``VecNormalize`` as the file says. The variants run one after the
other in this process: a ratio between them is measured in the same run, on the same machine.
``--torch-threads`` runs each variant with each of torch's intra-op thread counts (``default``: torch's own,
one per core), set with ``torch.set_num_threads`` before the variant starts. ``--hyperparams`` runs each
variant with each RL-Zoo-format file (``recipe``: the id's own), so that an ablation's batch shape is timed
beside the recipe's.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any


def measure(env_id: str, variant: str, seconds: float, seed: int = 0, threads: int | None = None,
            hyperparams: Path | None = None, config: dict[str, Any] | None = None) -> dict[str, Any]:
    """Train one variant for ``seconds`` (with ``threads`` torch threads, where given); steps/s and time shares.

    ``hyperparams``: an RL-Zoo-format file with the id's entry (default the id's recipe); ``config``: overrides
    of the id's defaults.
    """
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    import tcenv  # noqa: F401  (registers the ids)
    from agents.rl.sb3_vec_env import NativeVecEnv
    from tcenv.envs.registration import env_version

    if threads is not None:
        torch.set_num_threads(threads)
    from_scratch = _load_from_scratch()
    hp = from_scratch.hyperparameters("ppo", hyperparams, env_id)
    n_envs = int(hp.pop("n_envs"))
    norm = hp.pop("normalize")
    for key in ("n_timesteps", "env_kwargs"):
        hp.pop(key, None)
    policy = hp.pop("policy")
    if variant == "native":
        venv: Any = VecMonitor(NativeVecEnv(n_envs, config or {}, version=env_version(env_id)))
        venv.seed(seed)
    elif variant == "dummy":
        venv = make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs={"config": config or {}})
    else:
        raise ValueError(f"variant {variant!r}: allowed dummy, native")
    venv = VecNormalize(venv, **norm) if norm else venv
    update_s = [0.0]

    class TimedPPO(PPO):
        def train(self) -> None:
            t = time.perf_counter()
            super().train()
            update_s[0] += time.perf_counter() - t

    model = TimedPPO(policy, venv, seed=seed, verbose=0, device="cpu", **hp)
    deadline = [0.0]

    class Clock(BaseCallback):
        def _on_step(self) -> bool:
            return time.perf_counter() < deadline[0]

    model.learn(2 * n_envs * int(hp.get("n_steps", 2048)))  # compiles and warms up, not counted
    steps0, update_s[0] = model.num_timesteps, 0.0
    t0 = time.perf_counter()
    deadline[0] = t0 + seconds
    model.learn(10**9, callback=Clock(), reset_num_timesteps=False)
    wall = time.perf_counter() - t0
    steps = model.num_timesteps - steps0
    return {"variant": variant, "hyperparams": hyperparams.stem if hyperparams else "recipe",
            "torch_threads": torch.get_num_threads(), "n_envs": n_envs, "n_steps": int(hp.get("n_steps", 2048)),
            "steps": steps,
            "wall_s": wall, "steps_per_s": steps / wall,
            "update_share": update_s[0] / wall, "rollout_share": 1.0 - update_s[0] / wall}


def _load_from_scratch() -> Any:
    import importlib.util

    spec = importlib.util.spec_from_file_location("from_scratch", Path(__file__).with_name("from_scratch.py"))
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main() -> None:  # noqa: D103
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env-id", default="tcenv/Acceleration-v3")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--variants", default="dummy,native")
    ap.add_argument("--torch-threads", default="default",
                    help="comma-separated torch thread counts to run each variant with (default: torch's own)")
    ap.add_argument("--hyperparams", default="recipe",
                    help="comma-separated RL-Zoo-format files to run each variant with (recipe: the id's own file)")
    ap.add_argument("--config", type=json.loads, default=None,
                    help="overrides of the id's defaults as JSON, for every variant "
                         "(e.g. '{\"action_shape\": \"joint\"}')")
    args = ap.parse_args()
    import torch

    own = torch.get_num_threads()  # torch's own count, read before any variant changes it
    threads = [own if t.strip() == "default" else int(t) for t in args.torch_threads.split(",")]
    files = [None if f.strip() == "recipe" else Path(f.strip()) for f in args.hyperparams.split(",")]
    rows = [measure(args.env_id, v, args.seconds, threads=t, hyperparams=f, config=args.config)
            for f in files for v in args.variants.split(",") for t in threads]
    ref = rows[0]["steps_per_s"]
    print(f"{args.env_id} {json.dumps(args.config or {})}, {args.seconds:g} s each\n")
    print("| hyperparameters | variant | torch threads | n_envs x n_steps | steps/s | ratio to the first | "
          "update share | rollout share |\n|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['hyperparams']} | {r['variant']} | {r['torch_threads']} | {r['n_envs']} x {r['n_steps']} | "
              f"{r['steps_per_s']:.0f} | {r['steps_per_s'] / ref:.2f} | {r['update_share']:.0%} | "
              f"{r['rollout_share']:.0%} |")


if __name__ == "__main__":
    main()
