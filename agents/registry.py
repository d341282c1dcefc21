"""Policies by name, by ``package.module:attr``, or by shift-map file path.

``make_policy("paper")``, ``make_policy("mypkg.policies:MyPolicy")`` (a Policy subclass, a factory
or an instance), ``make_policy("maps/my_map.toml")`` (a shift map).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path

from agents.base import Policy
from agents.envelope_search import EnvelopeSearchPolicy
from agents.paper import PaperPolicy
from agents.random_policy import RandomPolicy
from agents.rpm_threshold import RpmThresholdPolicy
from agents.shift_map import ShiftMapPolicy
from agents.tractive_envelope import TractiveEnvelopePolicy
from agents.tractive_optimal import TractiveOptimalPolicy


def _oracle() -> Policy:
    from agents.oracle import OraclePolicy

    return OraclePolicy()


def _ppo() -> Policy:
    try:
        from agents.ppo import load_ppo_policy

        return load_ppo_policy()
    except ImportError as exc:
        raise ValueError(f"policy 'ppo' needs the training extra: pip install -e '.[train]' ({exc})") from None


POLICIES: dict[str, Callable[[], Policy]] = {
    "paper": PaperPolicy,
    "rpm-threshold": RpmThresholdPolicy,
    "shift-map": ShiftMapPolicy,
    "tractive-optimal": TractiveOptimalPolicy,
    "tractive-envelope": TractiveEnvelopePolicy,
    "envelope-search": EnvelopeSearchPolicy,
    "oracle": _oracle,
    "random": RandomPolicy,
    "ppo": _ppo,
}


def schedule_type_policies() -> list[Callable[[], Policy]]:
    """The full-throttle schedules the oracle is seeded with (and must never be slower than): the
    rule-based ones and the envelope search."""
    return [PaperPolicy, RpmThresholdPolicy, ShiftMapPolicy, TractiveOptimalPolicy, TractiveEnvelopePolicy,
            EnvelopeSearchPolicy]


#: the rule-based policies (no search, no learning); the best of them is the bar a learnt policy must clear
RULE_BASED = ("paper", "rpm-threshold", "shift-map", "tractive-optimal", "tractive-envelope")


def make_policy(spec: str) -> Policy:
    """A policy from a registered name, ``package.module:attr`` or a shift-map ``.toml`` path."""
    if spec in POLICIES:
        return POLICIES[spec]()
    if spec.endswith(".toml"):
        if not Path(spec).is_file():
            raise ValueError(f"policy {spec!r}: shift-map file not found")
        return ShiftMapPolicy(spec)
    if ":" in spec:
        module_name, _, attr = spec.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            raise ValueError(f"policy {spec!r}: cannot import module {module_name!r} ({exc})") from None
        if not hasattr(module, attr):
            raise ValueError(f"policy {spec!r}: module {module_name!r} has no attribute {attr!r}")
        obj = getattr(module, attr)
        if isinstance(obj, type) or (callable(obj) and not hasattr(obj, "act")):
            obj = obj()
        if not (hasattr(obj, "act") and callable(obj.act)):
            raise ValueError(f"policy {spec!r}: {attr!r} is not a policy (needs act(readout) -> commands)")
        return obj  # type: ignore[no-any-return]
    raise ValueError(f"policy {spec!r} is unknown: allowed one of {sorted(POLICIES)}, a 'package.module:attr' "
                     "or a shift-map .toml path")
