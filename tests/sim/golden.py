"""Golden outputs of the 0.12.0 simulator and environments, bit for bit.

    python -m tests.sim.golden --write     # (re)write tests/sim/data/golden_0_12.json from this checkout

A fixed workload (two presets, protections off and on, shifts, lock-up, engine braking, hill starts, a
stall, sub-period durations, the single and the native vector env of v0 and v1) is run and every control
period's state is digested (SHA-256 of the raw bytes of ``S`` and ``I``; of each env step's observation,
reward, flags and info). The file was written with tcenv 0.12.0's kernel; ``test_golden.py`` checks that a
faster kernel or a leaner env step leaves every digest as it was, so that v0 and v1 stay reproducible.
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

GOLDEN = Path(__file__).with_name("data") / "golden_0_12.json"
PERIODS = 240  # control periods of each simulator case (24 s)
# the columns of S and I in 0.12.0: later ones (0.13.0's S_H and I_SUBSTEPS, the integrator's) are left out
NS_0_12, NI_0_12 = 28, 21


def _digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def _commands(rng: np.random.Generator, n: int, periods: int) -> np.ndarray:
    """Commands (periods, n, 3): a gear random walk, lock-up toggles, throttle mostly full, sometimes closed."""
    u = np.zeros((periods, n, 3))
    gear = np.ones(n)
    lock = np.zeros(n)
    for k in range(periods):
        step = rng.choice([-1, 0, 0, 0, 0, 0, 0, 0, 1, 1], size=n)
        gear = np.clip(gear + step, 1, 6)
        flip = rng.random(n) < 0.08
        lock = np.where(flip, 1.0 - lock, lock)
        thr = rng.choice([0.0, 0.35, 1.0, 1.0, 1.0, 1.0], size=n)
        u[k] = np.column_stack([gear, lock, thr])
    return u


def sim_cases() -> dict[str, Any]:
    """Per case: a digest of (S, I) after every call, and the final S and I as lists."""
    from tcenv.config.scenario import Scenario
    from tcenv.sim.simulator import Simulator

    scen = [
        Scenario(target_speed_kmh=200.0),
        Scenario(grade_pct=12.0, target_speed_kmh=200.0),
        Scenario(grade_pct=30.0, target_speed_kmh=200.0),
        Scenario(soil="soft", grade_pct=5.0, target_speed_kmh=200.0),
        Scenario(start_speed_kmh=25.0, start_gear=2, target_speed_kmh=200.0),
        Scenario(start_speed_kmh=40.0, start_gear=3, target_speed_kmh=60.0),
        Scenario(payload_kg=8000.0, grade_pct=8.0, target_speed_kmh=200.0),
        Scenario(grade_pct=5.0, adhesion_scale=0.1, target_speed_kmh=200.0),
        Scenario(grade_pct=-5.0, start_speed_kmh=30.0, start_gear=2, target_speed_kmh=200.0),
        Scenario(target_speed_kmh=35.0),
    ]
    out: dict[str, Any] = {}
    for preset in ("paper-14t", "fmtv"):
        for protections in (False, True):
            for parallel in (False, True):
                name = f"{preset}/protections={protections}/parallel={parallel}"
                rng = np.random.default_rng(0)
                sim = Simulator(preset, n=len(scen), protections=protections, parallel=parallel)
                sim.reset(scen, lockup=False)
                u = _commands(rng, len(scen), PERIODS)
                digests = []
                for k in range(PERIODS):
                    # mostly whole control periods, some shorter calls (a shift ramp cut by the period's end)
                    duration = 0.1 if k % 17 else 0.035
                    sim.advance(u[k], duration)
                    digests.append(_digest(sim.S[:, :NS_0_12], sim.I[:, :NI_0_12]))
                out[name] = {"digests": digests, "S": sim.S[:, :NS_0_12].tolist(), "I": sim.I[:, :NI_0_12].tolist()}
    return out


def _info_digest(info: dict[str, Any]) -> str:
    return hashlib.sha256(repr(sorted((k, repr(v)) for k, v in info.items())).encode()).hexdigest()[:16]


def env_cases(steps: int = 400) -> dict[str, Any]:
    """Per env id: a digest of every step's (obs, reward, terminated, truncated, info), resets included."""
    import gymnasium as gym

    import tcenv  # noqa: F401  (registers the ids)

    out: dict[str, Any] = {}
    for env_id in ("tcenv/Acceleration-v0", "tcenv/Acceleration-v1", "tcenv/AccelerationContinuous-v1"):
        for info_level in ("default", "full"):
            kwargs = {} if info_level == "default" else {"config": {"info": "full"}}
            env = gym.make(env_id, **kwargs)
            env.action_space.seed(1)
            obs, info = env.reset(seed=3)
            digests = [_digest(obs) + _info_digest(info)]
            for _ in range(steps):
                obs, rew, term, trunc, info = env.step(env.action_space.sample())
                digests.append(_digest(obs, np.float64(rew), np.array([term, trunc])) + _info_digest(info))
                if term or trunc:
                    obs, info = env.reset()
                    digests.append(_digest(obs) + _info_digest(info))
            out[f"{env_id}/info={info_level}"] = digests
        venv = gym.make_vec(env_id, num_envs=8, vectorization_mode="vector_entry_point")
        venv.action_space.seed(2)
        obs, info = venv.reset(seed=5)
        digests = [_digest(obs)]
        for _ in range(steps):
            obs, rew, term, trunc, info = venv.step(venv.action_space.sample())
            digests.append(_digest(obs, np.asarray(rew, dtype=np.float64), term, trunc)
                           + _info_digest({k: np.asarray(v).tolist() for k, v in info.items()}))
        out[f"{env_id}/vector"] = digests
    return out


def compute() -> dict[str, Any]:
    return {"sim": sim_cases(), "env": env_cases()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", action="store_true", help=f"write {GOLDEN.name}")
    args = ap.parse_args()
    data = compute()
    if args.write:
        GOLDEN.parent.mkdir(parents=True, exist_ok=True)
        GOLDEN.write_text(json.dumps(data, separators=(",", ":")))
        print(f"wrote {GOLDEN} ({GOLDEN.stat().st_size} bytes)")
    else:
        print(json.dumps({k: len(v) for k, v in data.items()}))


if __name__ == "__main__":
    main()
