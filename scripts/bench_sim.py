"""Simulator throughput beside Gymnasium's CartPole, measured in one run on this machine.

    python scripts/bench_sim.py [--seconds 1] [--repeats 3]

Prints control periods (0.1 s, 20 sub-steps of 5 ms) per second and sub-steps per second of the
simulator at N = 1 and N = 4096, next to CartPole-v1 steps/s (unwrapped) and CartPoleVectorEnv
env-steps/s at N = 4096, and the ratios to the targets of the simulator issue; each figure the median
of ``--repeats`` measurements.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np


def rate(fn, seconds: float, units_per_call: float, repeats: int = 3) -> float:
    """Units per second, the median of ``repeats`` measurements of ``once``."""
    return float(np.median([once(fn, seconds, units_per_call) for _ in range(repeats)]))


def once(fn, seconds: float, units_per_call: float) -> float:
    """Units per second: calls of ``fn`` (after one warm-up call) over ``seconds``, times ``units_per_call``."""
    fn()
    n = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        fn()
        n += 1
    return n * units_per_call / (time.perf_counter() - t0)


def main() -> None:
    """Measure and print the throughput figures (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=1.0, help="measuring time of one repeat")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    import gymnasium as gym
    from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

    from tcenv.config.scenario import Scenario
    from tcenv.sim.simulator import Simulator

    env = gym.make("CartPole-v1").unwrapped
    env.reset(seed=0)
    acts = np.random.default_rng(0).integers(0, 2, 4096)
    k = [0]

    def cp_step():
        _, _, term, _, _ = env.step(int(acts[k[0] % 4096]))
        k[0] += 1
        if term:
            env.reset()

    cartpole = rate(cp_step, args.seconds, 1, args.repeats)
    venv = CartPoleVectorEnv(num_envs=4096)
    venv.reset(seed=0)
    vacts = np.random.default_rng(1).integers(0, 2, (64, 4096))
    j = [0]

    def cpv_step():
        venv.step(vacts[j[0] % 64])
        j[0] += 1

    cartpole_vec = rate(cpv_step, args.seconds, 4096, args.repeats)

    rows = []
    for n in (1, 4096):
        sim = Simulator("paper-14t", n=n)
        u = np.ascontiguousarray(np.tile([1.0, 0.0, 1.0], (n, 1)))
        sub = round(0.1 / sim.substep_s)

        def reset_if_needed(sim=sim):
            if sim.S[0, 0] > 20.0:
                sim.reset(Scenario(target_speed_kmh=200.0))

        sim.reset(Scenario(target_speed_kmh=200.0))

        def checked(sim=sim, u=u):
            sim.advance(u, 0.1)
            reset_if_needed()

        def raw(sim=sim, u=u):
            sim.advance_valid(u, 0.1)
            reset_if_needed()

        for label, fn in (("advance (checked)", checked), ("advance_valid", raw)):
            periods = rate(fn, args.seconds, n, args.repeats)
            rows.append((n, label, periods, periods * sub))

    print(f"# Simulator throughput ({platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"numpy {np.__version__})\n")
    print(f"CartPole-v1 (unwrapped) steps/s:            {cartpole:12.4g}")
    print(f"CartPoleVectorEnv N=4096 env-steps/s:       {cartpole_vec:12.4g}\n")
    print("| N | call | vehicle-periods/s | sub-steps/s | target | ratio to target |")
    print("|---|---|---|---|---|---|")
    for n, label, periods, subs in rows:
        target = cartpole if n == 1 else 0.1 * cartpole_vec
        name = "1 x CartPole-v1" if n == 1 else "0.1 x CartPoleVectorEnv"
        print(f"| {n} | {label} | {periods:.4g} | {subs:.4g} | {target:.4g} ({name}) | {periods / target:.2f} |")


if __name__ == "__main__":
    main()
