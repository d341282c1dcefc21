"""rl_games' PPO trainer on tcenv's native vector env, with the SB3 recipe's settings; gaps to the oracle.

    python scripts/rlgames_ppo.py --seed 0 [--minutes 10] [--out out/rlgames]
    CFG='{"observation_lockup_reach": true, "action_shape": "joint"}'     # issue 27's runs:
    python scripts/rlgames_ppo.py --env-id tcenv/Acceleration-v3 --config "$CFG" --seed 0
    python scripts/from_scratch.py --table out/rlgames      # the same tables as the SB3 runs

Issue 27's comparison of training libraries (docs/results.md, 0.19.0): the same MDP, budget, validation and
final sets as ``scripts/from_scratch.py`` (its ``RunKeeper``), so that only the library differs. rl_games'
own ``Runner`` and ``a2c_discrete`` agent train; ``tcenv.envs.creator.make_vector_env`` (the native vector env,
one batched simulator; Gymnasium's ``SyncVectorEnv`` for the ids of many vehicles), with the same-step
autoreset rl_games expects, is registered as an rl_games vector env type (``RlGamesVecEnv``), its
truncations passed as ``time_outs`` for rl_games' value bootstrap. An ``AlgoObserver`` runs the validation
after each epoch that crosses ``--eval-every`` and ends the run at the wall budget.

The settings are the recipe file's (``agents/rl/hyperparams/from_scratch*.yml`` for the id: envs, rollout
length, minibatch, gamma, entropy coefficient) and SB3's PPO defaults for the rest, in rl_games' names
(``from_scratch.SB3_PPO_DEFAULTS``: learning rate 3e-4 constant, 10 mini-epochs, tau 0.95, clip 0.2,
``critic_coef`` 1 on rl_games' halved squared error, gradient norm 0.5, separate 64-64 tanh actor and critic,
running observation statistics, no value clipping). rl_games' own choices stay: its observation clamp to
+-5 standard deviations, its initialisation. ``torch_compile`` is off (rl_games' default is on): the
compilation would count in the wall budget, and needs a C compiler. A ``Discrete`` action only.
"""

from __future__ import annotations

import argparse
import copy
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
from from_scratch import (
    CHECKPOINTS,
    FINAL_SETS,
    SB3_PPO_HIDDEN,
    SELECT_ON,
    RunKeeper,
    _checkpoints,
    _final_sets,
    add_also_validate,
    greedy_policy,
    library_recipe,
)

#: rl_games' names of the env and of its vector env type, as registered by ``train``
RLG_ENV, RLG_VECENV = "tcenv", "TCENV_NATIVE"


class RlGamesVecEnv:
    """``make_vector_env`` as an rl_games ``IVecEnv``: numpy in and out, truncations as ``time_outs``."""

    def __init__(self, num_envs: int, env_id: str, config: dict[str, Any], seed: int) -> None:
        from gymnasium.vector import AutoresetMode

        from tcenv.envs.creator import make_vector_env

        self.env = make_vector_env(env_id, num_envs, config, AutoresetMode.SAME_STEP)
        self.seed_value = seed

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        obs, reward, term, trunc, _ = self.env.step(np.asarray(actions))
        # a truncation is no terminal state: rl_games adds gamma * V(s) for these rows (its value_bootstrap)
        infos = {"time_outs": trunc & ~term}
        return obs.astype(np.float32), reward.astype(np.float32), (term | trunc).astype(np.uint8), infos

    def reset(self) -> np.ndarray:
        obs, _ = self.env.reset(seed=self.seed_value)
        return obs.astype(np.float32)

    def seed(self, seed: int) -> None:
        self.seed_value = seed

    def has_action_masks(self) -> bool:
        return False

    def get_number_of_agents(self) -> int:
        return 1

    def get_env_info(self) -> dict[str, Any]:
        return {"action_space": self.env.single_action_space, "observation_space": self.env.single_observation_space,
                "agents": 1, "value_size": 1}

    def set_train_info(self, env_frames: int, *args: Any, **kwargs: Any) -> None:
        pass

    def get_env_state(self) -> None:
        return None

    def set_env_state(self, env_state: Any) -> None:
        pass

    def close(self) -> None:
        self.env.close()


class GreedyModel:
    """An rl_games model as a model with SB3's ``predict``: its most likely action (it normalises inside)."""

    def __init__(self, model: Any) -> None:
        self.model = model

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        import torch

        was_training = self.model.training
        self.model.eval()  # eval: the running observation statistics stay as they are
        with torch.no_grad():
            res = self.model({"is_train": False, "prev_actions": None,
                              "obs": torch.as_tensor(obs, dtype=torch.float32)})
        self.model.train(was_training)
        return res["logits"].argmax(-1).numpy(), None


def rlgames_params(hp: dict[str, Any], seed: int, max_frames: int, out: Path) -> dict[str, Any]:
    """rl_games' configuration of the recipe's settings ``hp`` (recipe file over ``SB3_PPO_DEFAULTS``)."""
    return {"params": {
        "seed": seed, "torch_threads": 0,  # 0: torch's own thread setting (OMP_NUM_THREADS), as SB3 runs
        "algo": {"name": "a2c_discrete"}, "model": {"name": "discrete_a2c"},
        "network": {"name": "actor_critic", "separate": True, "space": {"discrete": {}},
                    "mlp": {"units": list(SB3_PPO_HIDDEN), "activation": "tanh", "initializer": {"name": "default"},
                            "regularizer": {"name": "None"}}},
        "config": {
            "name": "tcenv", "env_name": RLG_ENV, "device": "cpu", "ppo": True, "multi_gpu": False,
            "torch_compile": False, "mixed_precision": False, "normalize_input": True, "normalize_value": False,
            "normalize_advantage": True, "value_bootstrap": True, "reward_shaper": {"scale_value": 1.0},
            "num_actors": int(hp["n_envs"]), "horizon_length": int(hp["n_steps"]),
            "minibatch_size": int(hp["batch_size"]), "mini_epochs": int(hp["n_epochs"]),
            "gamma": float(hp["gamma"]), "tau": float(hp["gae_lambda"]), "learning_rate": float(hp["learning_rate"]),
            "lr_schedule": "None", "kl_threshold": 0.008, "e_clip": float(hp["clip_range"]), "clip_value": False,
            "critic_coef": 2.0 * float(hp["vf_coef"]), "entropy_coef": float(hp["ent_coef"]),
            "grad_norm": float(hp["max_grad_norm"]), "truncate_grads": True, "bounds_loss_coef": 0.0,
            "max_frames": max_frames, "save_best_after": 10**9, "save_frequency": 0, "print_stats": False,
            "train_dir": str(out), "full_experiment_name": "rl_games", "env_config": {}}}}


def train(seed: int, minutes: float, eval_every: int, out: Path, env_id: str, config: dict[str, Any] | None = None,
          select_on: str = "mean_scenario_gap", timesteps: int | None = None,
          final_sets: tuple[str, ...] = FINAL_SETS, checkpoints: tuple[int, ...] = CHECKPOINTS,
          also_validate: tuple[dict[str, Any], ...] = ()) -> dict[str, Any]:
    """Train one seed with rl_games; returns (and writes) its record, as ``from_scratch.train`` does.

    ``also_validate``: other validation sets joined to the run's own for the choice (``from_scratch.train``'s).
    """
    t_start = time.perf_counter()
    import torch
    from rl_games.common import env_configurations, vecenv
    from rl_games.common.algo_observer import DefaultAlgoObserver
    from rl_games.torch_runner import Runner

    hp, made = library_recipe(env_id, config)
    env_config = made.config
    keeper = RunKeeper(env_config, out, select_on, checkpoints, ("model.pt",), t_start, also_validate)
    vecenv.register(RLG_VECENV, lambda name, n, **kw: RlGamesVecEnv(n, env_id, config or {}, seed))
    env_configurations.register(RLG_ENV, {"vecenv_type": RLG_VECENV,
                                          "env_creator": lambda **kw: RlGamesVecEnv(1, env_id, config or {}, seed)})
    total = int(hp["n_timesteps"]) if timesteps is None else int(timesteps)
    deadline = keeper.t_start + 60.0 * minutes

    def policy(model: Any) -> Any:
        return greedy_policy(GreedyModel(model), env_config)

    class Validate(DefaultAlgoObserver):
        """The validation runs and the wall budget, after each of rl_games' epochs."""

        def after_init(self, algo: Any) -> None:
            super().after_init(algo)
            self.next_eval, self.last_frame = eval_every, -1

        def after_print_stats(self, frame: int, epoch_num: int, total_time: float) -> None:
            super().after_print_stats(frame, epoch_num, total_time)
            if frame == self.last_frame:  # rl_games calls this twice per epoch (write_stats and train)
                return
            self.last_frame = frame
            out_of_time = time.perf_counter() > deadline or frame >= total
            if frame >= self.next_eval or out_of_time:
                self.next_eval += eval_every
                model = self.algo.model
                keeper.evaluate(frame, policy(model),
                                lambda where: torch.save(model.state_dict(), where / "model.pt"))
            if out_of_time:
                self.algo.max_frames = self.algo.frame  # rl_games ends the run at the end of this epoch

    observer = Validate()
    runner = Runner(algo_observer=observer)
    runner.load(rlgames_params(hp, seed, total, out))
    runner.run({"train": True, "play": False, "checkpoint": None, "sigma": None})
    algo = observer.algo
    frames = int(algo.frame)
    algo.vec_env.close()

    def load(prefix: str) -> Any:
        net = copy.deepcopy(algo.model)
        net.load_state_dict(torch.load(out / f"{prefix}model.pt", weights_only=True))
        return policy(net)

    about = {"algo": "rl_games-ppo", "env_id": env_id,
             "vec_env": f"{type(algo.vec_env.env).__name__} (rl_games IVecEnv)",
             "config_overrides": config or {}, "hyperparams": {k: hp[k] for k in sorted(hp)}, "seed": seed}
    return keeper.finish(load, final_sets, frames, about)


def main() -> None:
    """Parse the arguments and train one seed (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env-id", default="tcenv/Acceleration-v6")
    ap.add_argument("--config", type=json.loads, default=None, help="overrides of the env defaults as JSON")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--minutes", type=float, default=10.0, help="wall-time budget (default 10)")
    ap.add_argument("--timesteps", type=float, default=None, help="a step budget in place of the file's n_timesteps")
    ap.add_argument("--eval-every", type=int, default=200_000, help="timesteps between validation runs")
    ap.add_argument("--select-on", choices=SELECT_ON, default="mean_scenario_gap")
    ap.add_argument("--final-sets", default=",".join(FINAL_SETS))
    ap.add_argument("--checkpoints", default=",".join(f"{c:g}" for c in CHECKPOINTS))
    ap.add_argument("--out", type=Path, default=Path("out/rlgames"))
    ap.add_argument("--name", default=None, help="run directory name (default: rl_games-ppo-seed<seed>)")
    add_also_validate(ap)
    args = ap.parse_args()
    rec = train(args.seed, args.minutes, args.eval_every, args.out / (args.name or f"rl_games-ppo-seed{args.seed}"),
                args.env_id, args.config, args.select_on, None if args.timesteps is None else int(args.timesteps),
                _final_sets(args.final_sets), _checkpoints(args.checkpoints), tuple(args.also_validate))
    print(json.dumps({k: v for k, v in rec.items() if k != "hyperparams"}, indent=2))


if __name__ == "__main__":
    main()
