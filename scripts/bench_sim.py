"""Simulator throughput: the kernel per vehicle-period, beside Gymnasium's CartPole, measured in one run.

    python scripts/bench_sim.py [--seconds 2] [--repeats 3] [--oracle] [--integrator fixed|adaptive]

Rows (each figure the median of ``--repeats`` measurements):

- the kernel on one core (the serial kernel) at N = 4096, in microseconds per vehicle and control period
  (0.1 s), on two workloads: full throttle in 1st gear with the converter working (the workload of
  earlier releases' figures), and the paper schedule's commands on the default suite's scenarios
  replayed (shifts, lock-up, hills, soft soil);
- the kernel on all cores (the parallel kernel) at N = 4096, vehicle-periods per second, beside
  CartPoleVectorEnv's env-steps per second at N = 4096;
- ``Simulator.advance`` at N = 1 (checked and unchecked), beside CartPole-v1 unwrapped;
- with ``--oracle``: the oracle on the default suite with an empty cache and a warm numba cache, in
  seconds (wall), once.

Run it with ``PYTHONPATH`` pointing at another checkout to measure that one's simulator in the same
session (the script uses only ``Simulator``, ``accelerate`` and the paper policy).
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time

import numpy as np

N_WIDE = 4096
REPLAY_PERIODS = 150  # control periods of one replayed run (15 s)


def rate(fn, seconds: float, units_per_call: float, repeats: int) -> float:
    """Units per second: the median over ``repeats`` of calls of ``fn`` (after one warm-up) for ``seconds``."""
    out = []
    for _ in range(repeats):
        fn()
        n = 0
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            fn()
            n += 1
        out.append(n * units_per_call / (time.perf_counter() - t0))
    return float(np.median(out))


def main() -> None:
    """Measure and print the throughput figures (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=2.0, help="measuring time of one repeat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--oracle", action="store_true", help="also time the oracle on the default suite (about a minute)")
    ap.add_argument("--protections", action="store_true", help="the oracle under v1's TCU protections")
    ap.add_argument("--integrator", default=None, help="the simulator's integrator (default: the Simulator's)")
    args = ap.parse_args()

    import gymnasium as gym
    from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

    import tcenv
    from agents.baselines.paper import PaperPolicy
    from tcenv.config.scenario import Scenario
    from tcenv.config.suites import load_suite
    from tcenv.sim.run import accelerate
    from tcenv.sim.simulator import Simulator

    sim_kw = {} if args.integrator is None else {"integrator": args.integrator}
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
    venv = CartPoleVectorEnv(num_envs=N_WIDE)
    venv.reset(seed=0)
    vacts = np.random.default_rng(1).integers(0, 2, (64, N_WIDE))
    j = [0]

    def cpv_step():
        venv.step(vacts[j[0] % 64])
        j[0] += 1

    cartpole_vec = rate(cpv_step, args.seconds, N_WIDE, args.repeats)

    # workload 1: full throttle in 1st gear, converter working, restarted at 20 s
    def full_throttle(parallel: bool):
        sim = Simulator("paper-14t", n=N_WIDE, parallel=parallel, **sim_kw)
        u = np.ascontiguousarray(np.tile([1.0, 0.0, 1.0], (N_WIDE, 1)))
        sim.reset(Scenario(target_speed_kmh=200.0))

        def call():
            sim.advance_valid(u, 0.1)
            if sim.S[0, 0] > 20.0:
                sim.reset(Scenario(target_speed_kmh=200.0))
        return call

    # workload 2: the paper schedule's commands on the default suite, replayed open-loop
    suite = load_suite("default").scenarios
    record = accelerate(PaperPolicy(), suite, **sim_kw)
    cmds = np.zeros((REPLAY_PERIODS, len(suite), 3))
    for v in range(len(suite)):
        end = int(record.end_index[v])
        for p in range(REPLAY_PERIODS):
            cmds[p, v] = record.commands[min(p, end - 1), v]
    tiles = -(-N_WIDE // len(suite))
    replay_cmds = np.ascontiguousarray(np.tile(cmds, (1, tiles, 1))[:, :N_WIDE])
    replay_scen = [suite[i % len(suite)].replace(target_speed_kmh=200.0, time_limit_s=60.0) for i in range(N_WIDE)]

    def replay(parallel: bool):
        sim = Simulator("paper-14t", n=N_WIDE, parallel=parallel, **sim_kw)
        sim.reset(replay_scen)
        at = [0]

        def call():
            sim.advance_valid(replay_cmds[at[0]], 0.1)
            at[0] += 1
            if at[0] == REPLAY_PERIODS:
                sim.reset(replay_scen)
                at[0] = 0
        return call

    rows = []
    for label, make in (("full throttle, 1st gear", full_throttle), ("default suite, paper schedule", replay)):
        serial = rate(make(False), args.seconds, N_WIDE, args.repeats)
        both = rate(make(True), args.seconds, N_WIDE, args.repeats)
        rows.append((label, serial, both))

    single = Simulator("paper-14t", n=1, **sim_kw)
    single.reset(Scenario(target_speed_kmh=200.0))
    u1 = np.array([[1.0, 0.0, 1.0]])

    def checked():
        single.advance(u1, 0.1)
        if single.S[0, 0] > 20.0:
            single.reset(Scenario(target_speed_kmh=200.0))

    def unchecked():
        single.advance_valid(u1, 0.1)
        if single.S[0, 0] > 20.0:
            single.reset(Scenario(target_speed_kmh=200.0))

    n1_checked = rate(checked, args.seconds, 1, args.repeats)
    n1_raw = rate(unchecked, args.seconds, 1, args.repeats)

    print(f"# Simulator throughput (tcenv {tcenv.__version__} from {os.path.dirname(tcenv.__file__)}, "
          f"{platform.machine()}, {os.cpu_count()} cores, integrator {getattr(single, 'integrator', 'fixed')})\n")
    print(f"CartPole-v1 (unwrapped) steps/s: {cartpole:.4g}; CartPoleVectorEnv N={N_WIDE} env-steps/s: "
          f"{cartpole_vec:.4g}\n")
    print(f"| workload | kernel, one core, N = {N_WIDE}: us per vehicle-period | kernel, all cores: "
          "vehicle-periods/s | ratio to CartPoleVectorEnv |")
    print("|---|---|---|---|")
    for label, serial, both in rows:
        print(f"| {label} | {1e6 / serial:.3g} | {both:.3g} | {both / cartpole_vec:.4f} |")
    print(f"\nN = 1: advance (checked) {n1_checked:.3g} periods/s, advance_valid {n1_raw:.3g} periods/s; "
          f"ratios to CartPole-v1: {n1_checked / cartpole:.2f}, {n1_raw / cartpole:.2f}")

    if args.oracle:
        from agents.search.oracle import OraclePolicy

        with tempfile.TemporaryDirectory() as cache:
            os.environ["TCENV_CACHE_DIR"] = cache
            t0 = time.perf_counter()
            accelerate(OraclePolicy(progress=False), suite, protections=args.protections, **sim_kw)
            wall = time.perf_counter() - t0
        print(f"\noracle, default suite, protections {args.protections}, empty cache, warm numba: {wall:.1f} s")


if __name__ == "__main__":
    main()
