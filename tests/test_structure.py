"""The code's structure: layers, no import cycle (function-level imports included), one home per concept."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("tcenv", "agents")

#: layers, lowest first; a module may import only from its own layer or those below it
LAYERS = (
    ("tcenv.units", "tcenv.paths"),
    ("tcenv.physics",),
    ("tcenv.config",),
    ("tcenv.analysis",),
    ("tcenv.sim",),
    ("tcenv.envs",),
    ("agents",),
    ("tcenv.plots", "tcenv.commands", "tcenv.cli", "tcenv.__main__"),
)


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for f in (ROOT / pkg).rglob("*.py"):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def _imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """Every project module ``path`` imports, anywhere in the file (function bodies included)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        for name in names:
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name:
                found.add(name)
    return found


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    # a package's __init__ does not count as importing its submodules' importers
    return {m: _imports(p, modules) - {m} for m, p in modules.items()}


def _layer(module: str) -> int:
    if module == "tcenv":
        return 0  # the package root registers the envs lazily and holds the version
    for k, prefixes in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return k
    raise AssertionError(f"{module} is in no layer")


def test_no_import_cycle_including_function_level_imports():
    graph = _graph()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for dep in sorted(graph.get(m, ())):
            if dep in ("tcenv", "agents"):
                continue  # package roots: imported for their names, import nothing back
            if state.get(dep) == 1:
                cycle = [*stack[stack.index(dep):], dep]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if dep not in state:
                visit(dep)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_every_module_imports_only_its_layer_or_below():
    bad = []
    for m, deps in _graph().items():
        if m in ("tcenv", "agents"):
            continue
        for d in deps:
            if d not in ("tcenv", "agents") and _layer(d) > _layer(m):
                bad.append(f"{m} imports {d}")
    assert not bad, bad


def test_physics_imports_no_gymnasium():
    for f in (ROOT / "tcenv" / "physics").rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                assert not any(a.name.startswith("gymnasium") for a in node.names), f
            if isinstance(node, ast.ImportFrom):
                assert not (node.module or "").startswith("gymnasium"), f


def _constants(value: float) -> list[str]:
    hits = []
    for pkg in (*PACKAGES, "scripts"):
        for f in (ROOT / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, ast.Constant) and type(node.value) in (int, float) and node.value == value:
                    hits.append(f"{f.relative_to(ROOT)}:{node.lineno}")
    return hits


def test_km_h_conversion_lives_in_units_only():
    assert _constants(3.6) == ["tcenv/units.py:" + str(next(
        i for i, line in enumerate((ROOT / "tcenv" / "units.py").read_text().splitlines(), 1)
        if line.startswith("M_S_TO_KMH ="))), ]


def test_one_gear_count_constant():
    defs = []
    for pkg in PACKAGES:
        for f in (ROOT / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "N_GEARS"
                                                        for t in node.targets):
                    defs.append(str(f.relative_to(ROOT)))
    assert defs == ["tcenv/physics/gearbox.py"]
    # and the faces that depend on it use it
    import gymnasium as gym

    from tcenv.config.driveline import GearboxConfig
    from tcenv.physics.gearbox import N_GEARS

    env = gym.make("tcenv/Acceleration-v0")
    assert env.action_space.nvec[0] == N_GEARS
    assert len(GearboxConfig().ratios) == N_GEARS
    env.close()


def test_one_observation_table_and_one_schedule_memo():
    tables, memos = [], []
    for pkg in PACKAGES:
        for f in (ROOT / pkg).rglob("*.py"):
            text = f.read_text()
            tree = ast.parse(text)
            for node in ast.walk(tree):
                if isinstance(node, (ast.Assign, ast.AnnAssign)):
                    targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                    if any(isinstance(t, ast.Name) and t.id == "OBSERVATION" for t in targets):
                        tables.append(str(f.relative_to(ROOT)))
            # a policy's own per-scenario memo would be a dict keyed by raw scenario columns
            if pkg == "agents" and ("_cache[key]" in text or "sim.X[" in text or "tcenv.sim import layout" in text):
                memos.append(str(f.relative_to(ROOT)))
    assert tables == ["tcenv/envs/observation.py"]
    assert memos == []
