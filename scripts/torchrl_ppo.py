"""PPO from TorchRL's parts on tcenv's native vector env, with the SB3 recipe's settings; gaps to the oracle.

    python scripts/torchrl_ppo.py --seed 0 [--minutes 10] [--out out/torchrl]
    CFG='{"observation_lockup_reach": true, "action_shape": "joint"}'     # issue 27's runs:
    python scripts/torchrl_ppo.py --env-id tcenv/Acceleration-v3 --config "$CFG" --seed 0
    python scripts/from_scratch.py --table out/torchrl      # the same tables as the SB3 runs

Issue 27's comparison of training libraries (docs/results.md, 0.19.0): the same MDP, budget, validation and
final sets as ``scripts/from_scratch.py`` (its ``RunKeeper``), so that only the library differs. TorchRL has
no finished PPO trainer outside its experimental Hydra configs; its PPO is the loop of its own tutorial
(``coding_ppo``) over its parts:

- ``GymWrapper`` of ``tcenv.envs.creator.make_vector_env``: tcenv's native vector env (one batched simulator;
  Gymnasium's ``SyncVectorEnv`` for the ids of many vehicles), with same-step autoreset, the mode TorchRL's
  wrapper accepts;
- ``VecNormV2`` on the observation (running statistics, as SB3's ``VecNormalize``);
- ``Collector``, ``GAE``, ``ClipPPOLoss``, a ``ReplayBuffer`` sampled without replacement.

The settings are the recipe file's (``agents/rl/hyperparams/from_scratch*.yml`` for the id: envs, rollout
length, minibatch, gamma, entropy coefficient) and SB3's PPO defaults for the rest (learning rate 3e-4,
10 epochs, GAE lambda 0.95, clip 0.2, value coefficient 0.5 on the squared error, gradient norm 0.5,
separate 64-64 tanh actor and critic, advantages normalised per minibatch, computed once per rollout);
TorchRL's own initialisation of its ``MLP`` (SB3's is orthogonal).
A ``Discrete`` action only (the joint action of v6, or ``action_shape = "joint"``).
"""

from __future__ import annotations

import argparse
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

#: SB3's Adam epsilon for PPO's policies (ActorCriticPolicy's optimizer_kwargs)
ADAM_EPS = 1e-5


class GreedyActor:
    """The trained actor as a model with SB3's ``predict``: its most likely action on normalised observations."""

    def __init__(self, actor_net: Any, loc: Any, scale: Any) -> None:
        self.actor_net, self.loc, self.scale = actor_net, loc, scale

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        import torch

        with torch.no_grad():
            x = (torch.as_tensor(obs, dtype=torch.float32) - self.loc) / self.scale
            return self.actor_net(x).argmax(-1).numpy(), None


def _mlp(n_in: int, n_out: int) -> Any:
    from torch import nn
    from torchrl.modules import MLP

    return MLP(in_features=n_in, out_features=n_out, num_cells=list(SB3_PPO_HIDDEN), activation_class=nn.Tanh)


def train(seed: int, minutes: float, eval_every: int, out: Path, env_id: str, config: dict[str, Any] | None = None,
          select_on: str = "mean_scenario_gap", timesteps: int | None = None,
          final_sets: tuple[str, ...] = FINAL_SETS, checkpoints: tuple[int, ...] = CHECKPOINTS,
          info: str = "none", also_validate: tuple[dict[str, Any], ...] = ()) -> dict[str, Any]:
    """Train one seed with TorchRL; returns (and writes) its record, as ``from_scratch.train`` does.

    ``info``: the training env's ``EnvConfig.info`` (``"none"``: TorchRL's ``GymWrapper`` turns every info key
    into a tensor at every step, 1.6 times the steps/s without them; the env's own level with ``"config"``).
    ``also_validate``: other validation sets joined to the run's own for the choice (``from_scratch.train``'s).
    """
    t_start = time.perf_counter()
    import torch
    from gymnasium.vector import AutoresetMode
    from tensordict.nn import TensorDictModule
    from torch.distributions import Categorical
    from torchrl.collectors import Collector
    from torchrl.data import LazyTensorStorage, ReplayBuffer
    from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
    from torchrl.envs import GymWrapper, TransformedEnv, VecNormV2
    from torchrl.modules import ProbabilisticActor, ValueOperator
    from torchrl.objectives import ClipPPOLoss
    from torchrl.objectives.value import GAE

    from tcenv.envs.creator import make_vector_env

    hp, made = library_recipe(env_id, config)
    env_config = made.config
    keeper = RunKeeper(env_config, out, select_on, checkpoints, ("agent.pt",), t_start, also_validate)
    torch.manual_seed(seed)
    n_envs, n_steps, batch_size = int(hp["n_envs"]), int(hp["n_steps"]), int(hp["batch_size"])
    train_config = dict(config or {}) if info == "config" else {**(config or {}), "info": info}
    base = make_vector_env(env_id, n_envs, train_config, AutoresetMode.SAME_STEP)
    vecnorm = VecNormV2(in_keys=["observation"], decay=1.0, reduce_batch_dims=True)
    env = TransformedEnv(GymWrapper(base, categorical_action_encoding=True, device="cpu"), vecnorm)
    env.set_seed(seed)
    n_obs, n_act = int(made.observation_space.shape[0]), int(made.action_space.n)
    actor_net, critic_net = _mlp(n_obs, n_act), _mlp(n_obs, 1)
    actor = ProbabilisticActor(TensorDictModule(actor_net, in_keys=["observation"], out_keys=["logits"]),
                               in_keys=["logits"], spec=env.action_spec, distribution_class=Categorical,
                               return_log_prob=True)
    critic = ValueOperator(critic_net, in_keys=["observation"])
    frames_per_batch = n_envs * n_steps
    collector = Collector(env, actor, frames_per_batch=frames_per_batch, total_frames=-1)
    advantage = GAE(gamma=float(hp["gamma"]), lmbda=float(hp["gae_lambda"]), value_network=critic,
                    average_gae=False)
    loss_module = ClipPPOLoss(actor, critic, clip_epsilon=float(hp["clip_range"]), entropy_bonus=True,
                              entropy_coeff=float(hp["ent_coef"]), critic_coeff=float(hp["vf_coef"]),
                              loss_critic_type="l2", normalize_advantage=True)
    optim = torch.optim.Adam(loss_module.parameters(), lr=float(hp["learning_rate"]), eps=ADAM_EPS)
    buffer = ReplayBuffer(storage=LazyTensorStorage(frames_per_batch), sampler=SamplerWithoutReplacement(),
                          batch_size=batch_size)
    total = int(hp["n_timesteps"]) if timesteps is None else int(timesteps)
    deadline = keeper.t_start + 60.0 * minutes

    def greedy() -> GreedyActor:
        return GreedyActor(actor_net, vecnorm.loc["observation"].detach().clone(),
                           vecnorm.scale["observation"].detach().clone())

    def save(where: Path) -> None:
        g = greedy()
        torch.save({"actor": actor_net.state_dict(), "loc": g.loc, "scale": g.scale, "n_obs": n_obs,
                    "n_act": n_act}, where / "agent.pt")

    frames, next_eval = 0, eval_every
    for data in collector:
        frames += data.numel()
        with torch.no_grad():
            advantage(data)
        buffer.extend(data.reshape(-1))
        for _ in range(int(hp["n_epochs"])):
            for _ in range(frames_per_batch // batch_size):
                losses = loss_module(buffer.sample())
                loss = losses["loss_objective"] + losses["loss_critic"] + losses["loss_entropy"]
                optim.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(loss_module.parameters(), float(hp["max_grad_norm"]))
                optim.step()
        collector.update_policy_weights_()
        out_of_time = time.perf_counter() > deadline or frames >= total
        if frames >= next_eval or out_of_time:
            next_eval += eval_every
            keeper.evaluate(frames, greedy_policy(greedy(), env_config), save)
        if out_of_time:
            break
    collector.shutdown()

    def load(prefix: str) -> Any:
        saved = torch.load(out / f"{prefix}agent.pt", weights_only=True)
        net = _mlp(int(saved["n_obs"]), int(saved["n_act"]))
        net.load_state_dict(saved["actor"])
        return greedy_policy(GreedyActor(net, saved["loc"], saved["scale"]), env_config)

    about = {"algo": "torchrl-ppo", "env_id": env_id, "vec_env": f"{type(base).__name__} (TorchRL GymWrapper)",
             "config_overrides": config or {}, "train_info": info, "hyperparams": {k: hp[k] for k in sorted(hp)},
             "seed": seed}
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
    ap.add_argument("--out", type=Path, default=Path("out/torchrl"))
    ap.add_argument("--name", default=None, help="run directory name (default: torchrl-ppo-seed<seed>)")
    ap.add_argument("--info", choices=("none", "thin", "full", "config"), default="none",
                    help="the training env's info level (default none: 1.6 times the steps/s of v3's thin info; "
                         "config: the id's own or --config's)")
    add_also_validate(ap)
    args = ap.parse_args()
    rec = train(args.seed, args.minutes, args.eval_every, args.out / (args.name or f"torchrl-ppo-seed{args.seed}"),
                args.env_id, args.config, args.select_on, None if args.timesteps is None else int(args.timesteps),
                _final_sets(args.final_sets), _checkpoints(args.checkpoints), args.info, tuple(args.also_validate))
    print(json.dumps({k: v for k, v in rec.items() if k != "hyperparams"}, indent=2))


if __name__ == "__main__":
    main()
