"""Policies by name, by ``package.module:attr``, or by shift-map file path.

``make_policy("paper")``, ``make_policy("mypkg.policies:MyPolicy")`` (a Policy subclass, a factory
or an instance), ``make_policy("maps/my_map.toml")`` (a shift map).

Registered names map to lazy ``"module:attr"`` entry points, as Gymnasium's registry does: nothing is
imported until a policy is made, so the registry imports no policy module and no policy module needs
the registry, but the reference, which is seeded by every registered policy (the oracle keeps its own
seed list of schedule-type policies).
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from agents.base import Policy

#: registered names -> ``"module:attr"`` of a Policy class or a factory returning a Policy
POLICIES: dict[str, str] = {
    "paper": "agents.baselines.paper:PaperPolicy",
    "rpm-threshold": "agents.baselines.rpm_threshold:RpmThresholdPolicy",
    "shift-map": "agents.baselines.shift_map:ShiftMapPolicy",
    "tractive-optimal": "agents.baselines.tractive_optimal:TractiveOptimalPolicy",
    "tractive-envelope": "agents.baselines.tractive_envelope:TractiveEnvelopePolicy",
    "envelope-search": "agents.search.envelope_search:EnvelopeSearchPolicy",
    "oracle": "agents.search.oracle:OraclePolicy",
    "reference": "agents.search.reference:ReferencePolicy",
    "random": "agents.baselines.random_policy:RandomPolicy",
    "ppo": "agents.rl.ppo:load_ppo_policy",
    "ppo-v1": "agents.rl.ppo:load_ppo_v1_policy",
    "ppo-general": "agents.rl.ppo:load_ppo_general_policy",
}

#: registered policies that need the training extra (stable-baselines3, torch)
TRAINING_EXTRA = frozenset({"ppo", "ppo-v1", "ppo-general"})

#: the rule-based policies (no search, no learning); the best of them is the bar a learnt policy must clear
RULE_BASED = ("paper", "rpm-threshold", "shift-map", "tractive-optimal", "tractive-envelope")


class MissingExtraError(ValueError):
    """A registered policy needs an optional extra that is not installed."""


def load_entry_point(spec: str) -> Any:
    """The object that ``"package.module:attr"`` names; ``ValueError`` naming what is missing."""
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"policy {spec!r}: cannot import module {module_name!r} ({exc})") from None
    if not hasattr(module, attr):
        raise ValueError(f"policy {spec!r}: module {module_name!r} has no attribute {attr!r}")
    return getattr(module, attr)


def _as_policy(obj: Any, spec: str) -> Policy:
    """An instance from a class or factory (or the instance itself), checked for ``act``."""
    if isinstance(obj, type) or (callable(obj) and not hasattr(obj, "act")):
        obj = obj()
    if not (hasattr(obj, "act") and callable(obj.act)):
        raise ValueError(f"policy {spec!r}: it is not a policy (needs act(readout) -> commands)")
    return obj  # type: ignore[no-any-return]


def make_policy(spec: str) -> Policy:
    """A policy from a registered name, ``package.module:attr`` or a shift-map ``.toml`` path."""
    if spec in POLICIES:
        try:
            return _as_policy(load_entry_point(POLICIES[spec]), spec)
        except (ImportError, ValueError) as exc:
            if spec in TRAINING_EXTRA and (isinstance(exc, ImportError) or "cannot import" in str(exc)):
                raise MissingExtraError(f"policy {spec!r} needs the training extra: pip install -e '.[train]' "
                                        f"({exc})") from None
            raise
    if spec.endswith(".toml"):
        if not Path(spec).is_file():
            raise ValueError(f"policy {spec!r}: shift-map file not found")
        shift_map = load_entry_point(POLICIES["shift-map"])
        return shift_map(spec)  # type: ignore[no-any-return]
    if ":" in spec:
        return _as_policy(load_entry_point(spec), spec)
    raise ValueError(f"policy {spec!r} is unknown: allowed one of {sorted(POLICIES)}, a 'package.module:attr' "
                     "or a shift-map .toml path")
