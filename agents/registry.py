"""Policies by name: ``make_policy("paper")``; more names arrive with the baselines."""

from __future__ import annotations

from collections.abc import Callable

from agents.base import Policy
from agents.paper import PaperPolicy

POLICIES: dict[str, Callable[[], Policy]] = {
    "paper": PaperPolicy,
}


def make_policy(spec: str) -> Policy:
    """A policy from its registered name."""
    if spec not in POLICIES:
        raise ValueError(f"policy {spec!r} is unknown: allowed one of {sorted(POLICIES)}")
    return POLICIES[spec]()
