"""scripts/torchrl_ppo.py: TorchRL's PPO parts on the native vector env, kept and reloaded by ``RunKeeper``."""

import csv

import numpy as np
import pytest
from extras import require
from library_run import check_also_validate_from_the_command_line, check_kept_models, import_script, patched_script

require("torchrl")

JOINT = {"observation_lockup_reach": True, "action_shape": "joint"}


def test_two_rollouts_keep_the_best_model_which_reloads_to_the_same_times(tmp_path, monkeypatch):
    tp, seen = patched_script("torchrl_ppo", monkeypatch)
    # the recipe's 32 envs x 128 steps: one rollout per validation
    rec = tp.train(0, 10.0, 4096, tmp_path / "run", "tcenv/Acceleration-v3", JOINT, timesteps=8192,
                   checkpoints=(4000,))
    check_kept_models(rec, seen, 4096)
    assert rec["algo"] == "torchrl-ppo" and rec["train_info"] == "none" and rec["hyperparams"]["n_envs"] == 32
    assert rec["hyperparams"]["n_epochs"] == 10 and rec["hyperparams"]["ent_coef"] == 0.01  # SB3's, the file's
    rows = list(csv.DictReader((tmp_path / "run" / "learning_curve.csv").open()))
    assert [int(r["timesteps"]) for r in rows] == [4096, 8192]
    assert (tmp_path / "run" / "checkpoint_4000_agent.pt").is_file()
    # from_scratch.py's tables read the record as an SB3 run's
    fs = import_script("from_scratch", monkeypatch)
    assert "| torchrl-ppo | v3 observation_lockup_reach=True action_shape=joint | 0 | 8,192 |" in fs.table(tmp_path)


def test_greedy_actor_is_the_argmax_on_the_normalised_observation(monkeypatch):
    import torch

    tp = import_script("torchrl_ppo", monkeypatch)
    net = torch.nn.Linear(3, 4, bias=False)
    with torch.no_grad():
        net.weight.copy_(torch.eye(4, 3))  # logits = the normalised observation, then a zero
    loc, scale = torch.tensor([1.0, 1.0, 1.0]), torch.tensor([1.0, 2.0, 0.5])
    actions, _ = tp.GreedyActor(net, loc, scale).predict(np.array([[3.0, 3.0, 3.0], [0.0, 5.0, 1.0]]))
    # logits (2, 1, 4, 0) and (-1, 2, 0, 0)
    assert actions.tolist() == [2, 1]


def test_a_factored_action_is_refused_clearly(tmp_path, monkeypatch):
    tp, _ = patched_script("torchrl_ppo", monkeypatch)
    with pytest.raises(ValueError, match="takes a Discrete one"):
        tp.train(0, 1.0, 4096, tmp_path / "run", "tcenv/Acceleration-v3", timesteps=4096)



def test_also_validate_goes_from_the_command_line_to_the_run(monkeypatch, tmp_path):
    check_also_validate_from_the_command_line("torchrl_ppo", monkeypatch, tmp_path)
