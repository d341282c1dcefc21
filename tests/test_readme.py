"""README and CI stay in step: .ci/run runs the README's test command."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    commands = [ln.strip() for ln in readme.splitlines() if ln.startswith("python3 -m venv")]
    assert len(commands) == 2, "README gives exactly two set-up-and-run commands"
    test_cmd = next(c for c in commands if "pytest" in c)
    assert test_cmd in ci


def _python_blocks(section: str) -> str:
    """The ```python blocks of the README section headed ``## {section}``."""
    text = (ROOT / "README.md").read_text()
    body = text.split(f"\n## {section}\n", 1)[1].split("\n## ", 1)[0]
    return "\n".join(part.split("```", 1)[0] for part in body.split("```python\n")[1:])


def test_readme_library_and_environment_examples_run(monkeypatch):
    monkeypatch.chdir(ROOT)  # the examples name data files relative to the checkout
    for section in ("Environments", "Library"):
        code = _python_blocks(section)
        assert code.strip(), section
        exec(compile(code, f"README {section}", "exec"), {})
