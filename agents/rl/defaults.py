"""Defaults of a training run, shared by ``agents.rl.training.train`` and ``tcenv train``.

A module of constants only, so that the command line can show them without the training extra.
"""

from __future__ import annotations

EVAL_SUITE = "default"  # the fixed evaluation suite (never the held-out one)
EVAL_FREQ = 100_000  # timesteps between evaluations
CHECKPOINT_FREQ = 250_000  # timesteps between checkpoints
