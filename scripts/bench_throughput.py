"""Environment throughput beside Gymnasium's CartPole, measured in one run on this machine.

    python scripts/bench_throughput.py [--env-id tcenv/Acceleration-v1] [--seconds 1] [--ppo-steps 20000]

Actions are sampled before timing (``Box.sample()`` alone costs ~20 us). Prints steps/s of the newest
env id with its defaults (unwrapped and through ``gym.make``), of its native vector env at N = 1, 64,
1024, 4096, of CartPole-v1 and CartPoleVectorEnv at the same N, and the ratios: each figure the median
of 3 repeats, tcenv and CartPole measured alternately in this run. Then the environment's share of wall
time inside a Stable-Baselines3 PPO training run on the native vector env.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym
import numpy as np


def steps_per_s(env, actions: np.ndarray, seconds: float, per_call: int, vector: bool) -> float:
    """Env steps per second of ``env`` over ``seconds`` (``per_call`` a call; a single env resets at episode end)."""
    env.reset(seed=0)
    k, n = 0, 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        out = env.step(actions[k % len(actions)])
        k += 1
        n += per_call
        if not vector and (out[2] or out[3]):
            env.reset()
    return n / (time.perf_counter() - t0)


def median_of(repeats: int, fn) -> float:
    """The median of ``repeats`` calls of ``fn``."""
    return float(np.median([fn() for _ in range(repeats)]))


def main() -> None:
    """Measure and print the throughput figures (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env-id", default=None, help="default: the newest tcenv id")
    ap.add_argument("--seconds", type=float, default=1.0, help="measuring time of one repeat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--ppo-steps", type=int, default=20000)
    args = ap.parse_args()

    from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

    from tcenv.envs.registration import NEWEST_ENV_ID, env_version

    env_id = args.env_id or NEWEST_ENV_ID
    rng = np.random.default_rng(0)
    single = gym.make(env_id)
    acts = np.array([single.action_space.sample() for _ in range(1000)])
    cp_acts = rng.integers(0, 2, 1000)
    cp_raw, cp_made = gym.make("CartPole-v1").unwrapped, gym.make("CartPole-v1")

    def pair(env, a, cp, ca, per_call, vector):
        ours = median_of(args.repeats, lambda: steps_per_s(env, a, args.seconds, per_call, vector))
        theirs = median_of(args.repeats, lambda: steps_per_s(cp, ca, args.seconds, per_call, vector))
        return ours, theirs

    rows = []
    ra, rb = pair(single.unwrapped, acts, cp_raw, cp_acts, 1, False)
    rows.append((f"{env_id} unwrapped", ra, "CartPole-v1 unwrapped", rb))
    ra, rb = pair(single, acts, cp_made, cp_acts, 1, False)
    rows.append((f"{env_id} gym.make", ra, "CartPole-v1 gym.make", rb))
    for n in (1, 64, 1024, 4096):
        venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
        va = np.array([venv.action_space.sample() for _ in range(8)])
        cpv = CartPoleVectorEnv(num_envs=n)
        ca = rng.integers(0, 2, (8, n))
        ra, rb = pair(venv, va, cpv, ca, n, True)
        rows.append((f"native vector env N={n}", ra, f"CartPoleVectorEnv N={n}", rb))

    print(f"# Throughput on {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}\n")
    print("| tcenv | steps/s | CartPole | steps/s | ratio |")
    print("|---|---|---|---|---|")
    for a, ra, b, rb in rows:
        print(f"| {a} | {ra:.3g} | {b} | {rb:.3g} | {ra / rb:.3f} |")

    if args.ppo_steps > 0:
        from stable_baselines3 import PPO

        from agents.rl.sb3_vec_env import NativeVecEnv

        venv = NativeVecEnv(64, version=env_version(env_id))  # the env id's version, its defaults
        env_time = [0.0]
        inner = venv.step_wait

        def timed():
            t = time.perf_counter()
            out = inner()
            env_time[0] += time.perf_counter() - t
            return out

        venv.step_wait = timed  # type: ignore[method-assign]
        model = PPO("MlpPolicy", venv, n_steps=64, batch_size=1024, n_epochs=4, seed=0, device="cpu")
        t0 = time.perf_counter()
        model.learn(total_timesteps=args.ppo_steps)
        wall = time.perf_counter() - t0
        print(f"\nPPO (64 native envs, n_steps 64, batch 1024, 4 epochs), {args.ppo_steps} steps: wall {wall:.1f} s, "
              f"env share {100 * env_time[0] / wall:.1f} %, {args.ppo_steps / wall:.0f} steps/s")


if __name__ == "__main__":
    main()
