"""Environment throughput beside Gymnasium's CartPole, measured in one run on this machine.

    python scripts/bench_throughput.py [--seconds 2] [--ppo-steps 20000]

Actions are sampled before timing (``Box.sample()`` alone costs ~20 us). Prints steps/s of
``tcenv/Acceleration-v0`` (unwrapped and through ``gym.make``), of the native vector env at
N = 1, 64, 1024, 4096, of CartPole-v1 and CartPoleVectorEnv at the same N, the ratios, and the
environment's share of wall time inside a Stable-Baselines3 PPO training run.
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


def main() -> None:
    """Measure and print the throughput figures (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--ppo-steps", type=int, default=20000)
    args = ap.parse_args()

    from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

    import tcenv  # noqa: F401

    rng = np.random.default_rng(0)
    single = gym.make("tcenv/Acceleration-v0")
    acts = np.array([single.action_space.sample() for _ in range(1000)])
    cp_acts = rng.integers(0, 2, 1000)
    rows = [
        ("tcenv/Acceleration-v0 unwrapped", steps_per_s(single.unwrapped, acts, args.seconds, 1, False),
         "CartPole-v1 unwrapped", steps_per_s(gym.make("CartPole-v1").unwrapped, cp_acts, args.seconds, 1, False)),
        ("tcenv/Acceleration-v0 gym.make", steps_per_s(single, acts, args.seconds, 1, False),
         "CartPole-v1 gym.make", steps_per_s(gym.make("CartPole-v1"), cp_acts, args.seconds, 1, False)),
    ]
    for n in (1, 64, 1024, 4096):
        venv = gym.make_vec("tcenv/Acceleration-v0", num_envs=n, vectorization_mode="vector_entry_point")
        va = np.array([venv.action_space.sample() for _ in range(8)])
        cpv = CartPoleVectorEnv(num_envs=n)
        ca = rng.integers(0, 2, (8, n))
        rows.append((f"native vector env N={n}", steps_per_s(venv, va, args.seconds, n, True),
                     f"CartPoleVectorEnv N={n}", steps_per_s(cpv, ca, args.seconds, n, True)))

    print(f"# Throughput on {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}\n")
    print("| tcenv | steps/s | CartPole | steps/s | ratio |")
    print("|---|---|---|---|---|")
    for a, ra, b, rb in rows:
        print(f"| {a} | {ra:.3g} | {b} | {rb:.3g} | {ra / rb:.3f} |")

    if args.ppo_steps > 0:
        from stable_baselines3 import PPO

        from agents.rl.sb3_vec_env import NativeVecEnv

        venv = NativeVecEnv(64, config={"randomize": True})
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
