"""Defaults of a training run, shared by ``agents.rl.training.train`` and ``tcenv train``.

A module of constants only, so that the command line can show them without the training extra.
"""

from __future__ import annotations

VALIDATION = "validation"  # the name of the validation set (agents.rl.validation) as an evaluation suite
EVAL_SUITE = VALIDATION  # models are chosen on the validation set, never on the default or held-out suite
EVAL_FREQ = 100_000  # timesteps between evaluations
CHECKPOINT_FREQ = 250_000  # timesteps between checkpoints
