"""Shift policies for tcenv: rule-based baselines, the oracle and the trained PPO policy.

``make_policy(spec)`` builds any of them by name; ``load_ppo()`` loads the shipped PPO model
(needs the training extra: stable-baselines3 and torch).
"""

from __future__ import annotations

from typing import Any


def make_policy(spec: str) -> Any:
    """A policy by name, ``package.module:attr`` or shift-map path (see ``agents.registry``)."""
    from agents.registry import make_policy as _make

    return _make(spec)


def load_ppo(path: Any = None, config: Any = None) -> tuple[Any, Any, dict[str, Any]]:
    """``(model, obs_rms, metadata)`` of the shipped (or a given) PPO run; see ``agents.rl.ppo.load_ppo``."""
    from agents.rl.ppo import load_ppo as _load

    return _load(path, config)


__all__ = ["load_ppo", "make_policy"]
