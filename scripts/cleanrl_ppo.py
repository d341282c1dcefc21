"""A single-file PPO for ``MultiDiscrete`` actions over ``gym.make_vec``, in the style of CleanRL's scripts.

    python scripts/cleanrl_ppo.py [--env-id tcenv/Acceleration-v1] [--num-envs 16] [--minutes 10] [--seed 0]

It stands for the RL tooling users bring: nothing of tcenv but the registered id. The vector env is
``gym.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point")`` (tcenv's native vector env,
next-step autoreset, as Gymnasium's own vector envs), wrapped in Gymnasium's ``NormalizeObservation`` and
``RecordEpisodeStatistics``. The agent: separate actor and critic MLPs (64-64, tanh), one categorical
head per action component, GAE, clipped surrogate, value clipping, advantage normalisation; Adam with a
linear learning-rate decay. Writes ``agent.pt`` (weights and the observation statistics) and
``learning_curve.csv`` (episodes finished per update: mean return, mean length, success rate).
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from torch.distributions import Categorical


def layer(n_in: int, n_out: int, std: float = float(np.sqrt(2.0))) -> nn.Linear:
    """A linear layer with orthogonal weights and zero bias (CleanRL's ``layer_init``)."""
    lin = nn.Linear(n_in, n_out)
    nn.init.orthogonal_(lin.weight, std)
    nn.init.constant_(lin.bias, 0.0)
    return lin


class Agent(nn.Module):
    """Actor (one logit block per ``MultiDiscrete`` component) and critic."""

    def __init__(self, n_obs: int, nvec: np.ndarray) -> None:
        super().__init__()
        self.nvec = [int(n) for n in nvec]
        self.critic = nn.Sequential(layer(n_obs, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, 1, 1.0))
        self.actor = nn.Sequential(layer(n_obs, 64), nn.Tanh(), layer(64, 64), nn.Tanh(),
                                   layer(64, sum(self.nvec), 0.01))

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs).squeeze(-1)

    def act(self, obs: torch.Tensor, action: torch.Tensor | None = None, greedy: bool = False
            ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """(action, log-probability, entropy, value); ``greedy``: the most likely action of each component."""
        dists = [Categorical(logits=part) for part in torch.split(self.actor(obs), self.nvec, dim=-1)]
        if action is None:
            action = torch.stack([d.probs.argmax(-1) if greedy else d.sample() for d in dists], dim=-1)
        logp = torch.stack([d.log_prob(action[:, i]) for i, d in enumerate(dists)], dim=-1).sum(-1)
        ent = torch.stack([d.entropy() for d in dists], dim=-1).sum(-1)
        return action, logp, ent, self.value(obs)


def main() -> None:
    """Train (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env-id", default="tcenv/Acceleration-v1")
    ap.add_argument("--num-envs", type=int, default=16)
    ap.add_argument("--num-steps", type=int, default=256, help="rollout length per env")
    ap.add_argument("--total-timesteps", type=int, default=5_000_000)
    ap.add_argument("--minutes", type=float, default=10.0, help="wall-time budget")
    ap.add_argument("--lr", type=float, default=2.5e-4)
    ap.add_argument("--gamma", type=float, default=0.99)
    ap.add_argument("--gae-lambda", type=float, default=0.95)
    ap.add_argument("--minibatches", type=int, default=4)
    ap.add_argument("--epochs", type=int, default=4)
    ap.add_argument("--clip", type=float, default=0.2)
    ap.add_argument("--ent-coef", type=float, default=0.01)
    ap.add_argument("--vf-coef", type=float, default=0.5)
    ap.add_argument("--max-grad-norm", type=float, default=0.5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("out/cleanrl_ppo"))
    args = ap.parse_args()
    t_start = time.perf_counter()
    deadline = t_start + 60.0 * args.minutes

    import tcenv  # noqa: F401  (registers the ids; the only tcenv line)

    torch.manual_seed(args.seed)
    envs = gym.make_vec(args.env_id, num_envs=args.num_envs, vectorization_mode="vector_entry_point")
    envs = gym.wrappers.vector.RecordEpisodeStatistics(envs)
    envs = gym.wrappers.vector.NormalizeObservation(envs)
    assert isinstance(envs.single_action_space, gym.spaces.MultiDiscrete), "this PPO is for MultiDiscrete actions"
    n_obs = int(np.prod(envs.single_observation_space.shape))
    agent = Agent(n_obs, envs.single_action_space.nvec)
    opt = torch.optim.Adam(agent.parameters(), lr=args.lr, eps=1e-5)
    n, steps = args.num_envs, args.num_steps
    batch = n * steps
    updates = args.total_timesteps // batch
    obs_buf = torch.zeros((steps, n, n_obs))
    act_buf = torch.zeros((steps, n, len(agent.nvec)), dtype=torch.long)
    logp_buf, rew_buf, done_buf, val_buf = (torch.zeros((steps, n)) for _ in range(4))
    obs, _ = envs.reset(seed=args.seed)
    next_obs = torch.as_tensor(obs, dtype=torch.float32)
    next_done = torch.zeros(n)
    args.out.mkdir(parents=True, exist_ok=True)
    curve = []
    global_step = 0
    for update in range(updates):
        if time.perf_counter() > deadline:
            break
        for g in opt.param_groups:
            g["lr"] = args.lr * (1.0 - update / updates)
        returns_done, lengths_done, success_done = [], [], []
        for t in range(steps):
            global_step += n
            obs_buf[t], done_buf[t] = next_obs, next_done
            with torch.no_grad():
                action, logp, _, value = agent.act(next_obs)
            act_buf[t], logp_buf[t], val_buf[t] = action, logp, value
            obs, reward, term, trunc, info = envs.step(action.numpy())
            # next-step autoreset: the step after an episode end is a reset step (reward 0), masked as a boundary
            done = np.logical_or(term, trunc)
            rew_buf[t] = torch.as_tensor(reward, dtype=torch.float32)
            next_obs = torch.as_tensor(obs, dtype=torch.float32)
            next_done = torch.as_tensor(done, dtype=torch.float32)
            if "episode" in info:
                ended = info["_episode"]
                returns_done += list(info["episode"]["r"][ended])
                lengths_done += list(info["episode"]["l"][ended])
                success_done += list(np.asarray(info["is_success"])[ended])
        with torch.no_grad():
            next_value = agent.value(next_obs)
            adv = torch.zeros_like(rew_buf)
            last = torch.zeros(n)
            for t in reversed(range(steps)):
                nonterminal = 1.0 - (next_done if t == steps - 1 else done_buf[t + 1])
                v_next = next_value if t == steps - 1 else val_buf[t + 1]
                delta = rew_buf[t] + args.gamma * v_next * nonterminal - val_buf[t]
                last = delta + args.gamma * args.gae_lambda * nonterminal * last
                adv[t] = last
            ret = adv + val_buf
        b_obs, b_act = obs_buf.reshape(batch, n_obs), act_buf.reshape(batch, -1)
        b_logp, b_adv, b_ret, b_val = logp_buf.reshape(-1), adv.reshape(-1), ret.reshape(-1), val_buf.reshape(-1)
        mb = batch // args.minibatches
        for _ in range(args.epochs):
            perm = torch.randperm(batch)
            for start in range(0, batch, mb):
                i = perm[start:start + mb]
                _, logp, ent, value = agent.act(b_obs[i], b_act[i])
                ratio = (logp - b_logp[i]).exp()
                a = b_adv[i]
                a = (a - a.mean()) / (a.std() + 1e-8)
                pg = torch.max(-a * ratio, -a * ratio.clamp(1 - args.clip, 1 + args.clip)).mean()
                v_clip = b_val[i] + (value - b_val[i]).clamp(-args.clip, args.clip)
                v_loss = 0.5 * torch.max((value - b_ret[i]) ** 2, (v_clip - b_ret[i]) ** 2).mean()
                loss = pg - args.ent_coef * ent.mean() + args.vf_coef * v_loss
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                opt.step()
        row = {"timesteps": global_step, "wall_s": round(time.perf_counter() - t_start, 1),
               "episodes": len(returns_done),
               "mean_return": float(np.mean(returns_done)) if returns_done else float("nan"),
               "mean_length": float(np.mean(lengths_done)) if lengths_done else float("nan"),
               "success_rate": float(np.mean(success_done)) if success_done else float("nan")}
        curve.append(row)
        print(row, flush=True)
    norm = envs  # NormalizeObservation is the outermost wrapper
    torch.save({"agent": agent.state_dict(), "nvec": agent.nvec, "obs_mean": norm.obs_rms.mean,
                "obs_var": norm.obs_rms.var, "env_id": args.env_id, "timesteps": global_step,
                "wall_s": time.perf_counter() - t_start}, args.out / "agent.pt")
    with (args.out / "learning_curve.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(curve[0]))
        w.writeheader()
        w.writerows(curve)
    envs.close()


if __name__ == "__main__":
    main()
