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
