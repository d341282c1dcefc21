"""What a trained policy would do along its greedy run of one scenario: each action component's probabilities.

    python scripts/action_probabilities.py RUN [--suite default] [--scenario flat-0-80] [--every 10]
    python scripts/action_probabilities.py RUN --validation 64 [--config JSON]   # scenario 64 of a validation set
    python scripts/action_probabilities.py agents/rl/models/ppo_general_v6 --preset vi-heavy --suite hauler \
        --scenario soft-0-5 --every 1                                          # a shipped model on one vehicle

``RUN`` is a run directory of ``scripts/from_scratch.py`` (``record.json``, ``best_model.zip``, and
``vecnormalize.pkl`` where the observations were normalised), an installed model's directory
(``metadata.json``, ``model.zip``, ``vecnormalize.pkl``: ``agents/rl/models/*``) or a run of
``scripts/cleanrl_ppo.py`` (``agent.pt``). The env is the run's own id and config, on the named scenario of a
suite; ``--preset`` drives that one vehicle instead of the run's preset or vehicle set (a zero-shot trace).
The greedy action is taken (SB3's ``deterministic=True``: the argmax of each component, or of the joint
index where the id's action is joint, v6's) and every ``--every`` steps a row shows the state and the
probabilities the policy gave each component (of a joint action: its marginals, and the greedy index's own
probability). ``--validation I`` takes the ``I``-th scenario of the validation set of v1 with
``--config``'s overrides instead (v1's own by default),
the set and the names of ``scripts/from_scratch.py --validate RUN --worst N [--config JSON]``; the policy
still runs in its own env. This is how a greedy policy that
never upshifts shows itself: a gear component whose "up" stays below "hold" in a state that the
stochastic policy leaves quickly (docs/results.md, 0.8.0).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import tcenv  # noqa: F401  (registers the ids)
from agents.rl.validation import validation_scenarios
from tcenv.config.scenario import Scenario
from tcenv.config.suites import load_suite
from tcenv.envs.actions import config_nvec, joint_to_factored
from tcenv.envs.config import EnvConfig
from tcenv.envs.observation import OBSERVATION, speed_reference
from tcenv.physics.gearbox import N_GEARS
from tcenv.units import M_S_TO_KMH

_NAMES = [o.name for o in OBSERVATION]
#: the probabilities of each of the policy's action heads (one per component; one in all for a joint action)
Probabilities = Callable[[np.ndarray], list[np.ndarray]]


def sb3_model_file(run: Path) -> Path:
    """The SB3 model of a run: ``best_model.zip`` of a ``from_scratch.py`` run, ``model.zip`` of an installed one."""
    for name in ("best_model.zip", "model.zip"):
        if (run / name).is_file():
            return run / name
    raise SystemExit(f"{run}: no best_model.zip (a from_scratch.py run) or model.zip (an installed model)")


def run_env(run: Path) -> tuple[str, dict[str, Any]]:
    """The env id and config overrides a run trained on: ``record.json``'s or an installed ``metadata.json``'s."""
    if (run / "record.json").is_file():
        record = json.loads((run / "record.json").read_text())
        return str(record["env_id"]), dict(record.get("config_overrides") or {})
    if (run / "metadata.json").is_file():
        meta = json.loads((run / "metadata.json").read_text())
        return str(meta["env_id"]), dict(meta["env_config"])
    raise SystemExit(f"{run}: no record.json (a from_scratch.py run), metadata.json (an installed model) "
                     "or agent.pt (a cleanrl_ppo.py run)")


def sb3_probabilities(run: Path, env: gym.Env) -> Probabilities:
    """Per-head probabilities of an SB3 model, on the run's normalised observations."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    model = PPO.load(sb3_model_file(run), device="cpu")
    norm = run / "vecnormalize.pkl"
    vn = VecNormalize.load(str(norm), DummyVecEnv([lambda: env])) if norm.is_file() else None

    def probabilities(obs: np.ndarray) -> list[np.ndarray]:
        o = vn.normalize_obs(obs[None]) if vn is not None else obs[None]
        with torch.no_grad():
            dist = model.policy.get_distribution(torch.as_tensor(o, dtype=torch.float32))
        # MultiDiscrete: one Categorical per component; Discrete (a joint action): one over every index
        heads = dist.distribution if isinstance(dist.distribution, list) else [dist.distribution]
        return [d.probs.numpy()[0] for d in heads]

    return probabilities


def components(heads: list[np.ndarray], nvec: tuple[int, int, int], joint: bool
               ) -> tuple[list[np.ndarray], Any, np.ndarray, float]:
    """(each component's probabilities, the greedy action in the env's space, its components, its probability).

    A joint action's one head (``index = (gear * C + lock-up) * K + throttle level``) gives each component's
    marginal; its greedy action is the most probable index, as SB3's ``deterministic=True`` takes it, which
    need not be the triple of the marginals' modes.
    """
    if not joint:
        greedy = np.array([int(np.argmax(q)) for q in heads])
        return heads, greedy, greedy, float(np.prod([q[a] for q, a in zip(heads, greedy, strict=True)]))
    table = heads[0].reshape(nvec)
    marginals = [table.sum(axis=tuple(j for j in range(3) if j != i)) for i in range(3)]
    index = int(np.argmax(heads[0]))
    return marginals, index, joint_to_factored(index, nvec)[0], float(heads[0][index])


def cleanrl_probabilities(run: Path) -> tuple[str, Probabilities]:
    """The env id and per-component probabilities of a ``cleanrl_ppo.py`` agent (its own observation statistics)."""
    import torch

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from cleanrl_ppo import Agent

    saved = torch.load(run / "agent.pt", weights_only=False)
    agent = Agent(len(saved["obs_mean"]), np.array(saved["nvec"]))
    agent.load_state_dict(saved["agent"])
    mean, std = saved["obs_mean"], np.sqrt(saved["obs_var"] + 1e-8)

    def probabilities(obs: np.ndarray) -> list[np.ndarray]:
        o = torch.as_tensor(((obs - mean) / std)[None], dtype=torch.float32)
        with torch.no_grad():
            logits = torch.split(agent.actor(o), agent.nvec, dim=-1)
        return [torch.softmax(x, -1).numpy()[0] for x in logits]

    return str(saved["env_id"]), probabilities


def gear_header(config: EnvConfig) -> str:
    """The gear component's values: gears 1..6, or down / hold / up (one up per upshift offset, with its time)."""
    if config.gear_action != "relative":
        return " / ".join(str(g) for g in range(1, N_GEARS + 1))
    offsets = config.upshift_offsets_s
    ups = ["up"] if len(offsets) == 1 else [f"up +{t:.1f} s" for t in offsets]
    return " / ".join(["down", "hold", *ups])


def trace(run: Path, suite: str, scenario: str, every: int, validation: int | None = None,
          validation_config: dict[str, Any] | None = None, preset: str | None = None) -> list[str]:
    """The markdown rows of the greedy run (a header, a row per ``every`` steps, the outcome).

    ``preset``: the run's policy drives that preset alone (no vehicle set). ``validation``: the index of a
    scenario of the validation set of the run's env id with the overrides
    ``validation_config`` (none: the id's defaults), instead of ``suite``'s ``scenario``.
    """
    if (run / "agent.pt").is_file():
        env_id, probabilities = cleanrl_probabilities(run)
        overrides: dict[str, Any] = {}
    else:
        env_id, overrides = run_env(run)
    if preset is not None:  # one vehicle, not the run's set drawn around another centre
        overrides = {**overrides, "preset": preset, "vehicles": None, "random_follow_vehicle": False}
    env = gym.make(env_id, config=overrides)
    if validation is not None:
        drawn = validation_scenarios(gym.make(env_id, config=validation_config or {}).unwrapped.config)
        if not 0 <= validation < len(drawn):
            raise SystemExit(f"--validation {validation}: allowed 0..{len(drawn) - 1}")
        picked: Scenario | None = drawn[validation]
    else:
        picked = next((s for s in load_suite(suite).scenarios if s.name == scenario), None)
    if picked is None:
        raise SystemExit(f"scenario {scenario!r} is not in suite {suite!r}")
    scenario = picked.name
    if not (run / "agent.pt").is_file():
        probabilities = sb3_probabilities(run, env)
    obs, _ = env.reset(seed=0, options={"scenario": picked})
    # the speed entry's scale: 30 m/s, or the vehicle's own (EnvConfig.observation_speed_scale)
    v_ref = speed_reference(env.unwrapped.core.sim.driveline, env.unwrapped.config.observation_speed_scale)
    gear_head = gear_header(env.unwrapped.config)
    lockup_relative = env.unwrapped.config.lockup_action == "relative"
    lockup_head = "release / hold / engage" if lockup_relative else "engaged"
    nvec, joint = config_nvec(env.unwrapped.config), env.unwrapped.config.action_shape == "joint"
    rows = [f"| step | speed km/h | gear | engine / rated | lock-up | p(gear: {gear_head}) | "
            f"p(lock-up: {lockup_head}) | throttle level (p) | greedy action (p) |",
            "|---|---|---|---|---|---|---|---|---|"]
    for step in range(env.unwrapped.config.max_episode_steps):
        p, action, chosen, p_chosen = components(probabilities(obs), nvec, joint)
        p_lockup = p[1] if lockup_relative else p[1][1:]  # relative: all three; absolute: p(engaged)
        if step % every == 0:
            gear = obs[_NAMES.index("gear")] * (N_GEARS - 1) + 1
            rows.append(f"| {step} | {obs[_NAMES.index('speed')] * v_ref * M_S_TO_KMH:.1f} | {gear:.0f} | "
                        f"{obs[_NAMES.index('engine_speed')]:.2f} | {obs[_NAMES.index('lockup_fraction')]:.2f} | "
                        f"{' / '.join(f'{x:.3f}' for x in p[0])} | {' / '.join(f'{x:.3f}' for x in p_lockup)} | "
                        f"{chosen[2]} ({p[2][chosen[2]]:.2f}) | {' / '.join(str(int(c)) for c in chosen)} "
                        f"({p_chosen:.2f}) |")
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    outcome = (f"reached in {info['target_time_s']:.2f} s" if info["is_success"]
               else f"not reached ({info['speed_kmh']:.1f} km/h)")
    rows.append(f"\n{scenario}: {outcome}; {info['shifts']} shifts, {info['rejected_shifts']} refused")
    return rows


def main() -> None:
    """Print the trace (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path)
    ap.add_argument("--suite", default="default")
    ap.add_argument("--scenario", default="flat-0-80")
    ap.add_argument("--every", type=int, default=10, help="steps between rows")
    ap.add_argument("--validation", type=int, default=None,
                    help="the index of a scenario of a validation set (instead of --suite/--scenario)")
    ap.add_argument("--config", type=json.loads, default=None,
                    help="with --validation: the overrides of v1 whose validation set it is (default none)")
    ap.add_argument("--preset", default=None,
                    help="drive this preset (name or TOML path) alone instead of the run's vehicles")
    args = ap.parse_args()
    print("\n".join(trace(args.run, args.suite, args.scenario, args.every, args.validation, args.config,
                          args.preset)))


if __name__ == "__main__":
    main()
