"""The policy registry: lazy ``module:attr`` entry points, every one importable, clear errors."""

import pytest

from agents.base import Policy
from agents.registry import POLICIES, TRAINING_EXTRA, load_entry_point, make_policy


@pytest.mark.parametrize("name", sorted(POLICIES))
def test_every_registered_name_imports_and_makes_a_policy(name):
    target = load_entry_point(POLICIES[name])
    assert callable(target)
    policy = make_policy(name)
    assert isinstance(policy, Policy)
    assert callable(policy.act)
    if name not in TRAINING_EXTRA:
        assert policy.name == name  # the registered name is the policy's own


def test_the_registry_imports_no_policy_module():
    import ast
    from pathlib import Path

    tree = ast.parse(Path(__import__("agents.registry").registry.__file__).read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    imported |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not any(m and m.startswith(("agents.baselines", "agents.search", "agents.rl")) for m in imported)


@pytest.mark.parametrize(("spec", "message"), [
    ("no-such-policy", "is unknown"),
    ("agents.no_such_module:X", "cannot import module"),
    ("agents.registry:NoSuchThing", "has no attribute"),
    ("agents.registry:RULE_BASED", "is not a policy"),
    ("missing_map.toml", "shift-map file not found"),
])
def test_bad_specs_name_what_is_wrong(spec, message):
    with pytest.raises(ValueError, match=message):
        make_policy(spec)


def test_a_module_attr_spec_and_a_map_path_make_policies(tmp_path):
    from agents.baselines.shift_map import MAPS_DIR

    assert make_policy("agents.baselines.paper:PaperPolicy").name == "paper"
    assert make_policy(str(MAPS_DIR / "default.toml")).name == "shift-map"
