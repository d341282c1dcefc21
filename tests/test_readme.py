"""README and CI stay in step: .ci/run runs the README's test command."""

import json
import re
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


def _figure(pattern: str, text: str) -> list[str]:
    m = re.search(pattern, text)
    assert m, f"README no longer says {pattern!r}"
    return list(m.groups())


def _as_printed(value: float, printed: str) -> None:
    """``value`` rounds to ``printed`` at the printed number of decimals (tolerance: half the last digit)."""
    decimals = len(printed.partition(".")[2])
    assert abs(value - float(printed)) <= 0.5 * 10.0 ** -decimals + 1e-12, (value, printed)


def test_readme_physics_figures_are_what_the_commands_print(tmp_path):
    """Each figure of the README's physics paragraph, from the commands it names."""
    from tcenv.cli import main

    text = " ".join((ROOT / "README.md").read_text().split())
    assert main(["characteristics", "--preset", "paper-14t", "--out", str(tmp_path / "c")]) == 0
    assert main(["simulate", "--preset", "paper-14t", "--schedule", "paper", "--out", str(tmp_path / "s")]) == 0
    char = json.loads((tmp_path / "c" / "characteristics.json").read_text())
    run = json.loads((tmp_path / "s" / "run.json").read_text())

    stall, ratio = _figure(r"stall at (\d+) rpm \(([\d.]+) x rated\)", text)
    _as_printed(char["converter"]["full_throttle_stall_speed_rpm"], stall)
    _as_printed(char["converter"]["stall_speed_over_rated"], ratio)
    (lockup,) = _figure(r"lock-up in 1st gear at ([\d.]+) km/h", text)
    _as_printed(char["shift_speeds_kmh"]["lockup_gear1"], lockup)
    (ups,) = _figure(r"upshift speeds ([\d. /]+) km/h", text)
    printed = ups.split(" / ")
    assert len(printed) == len(char["shift_speeds_kmh"]["upshift"])
    for value, p in zip(char["shift_speeds_kmh"]["upshift"], printed, strict=True):
        _as_printed(value, p.strip())
    (top,) = _figure(r"top speed ([\d.]+) km/h", text)
    _as_printed(char["top_speed_kmh"], top)

    t60, t80 = _figure(r"reaches 60 km/h in ([\d.]+) s and 80 km/h in ([\d.]+) s", text)
    _as_printed(run["time_0_60_kmh_s"], t60)
    _as_printed(run["time_to_target_s"], t80)
    residual, work = _figure(r"residual of (-?[\d.]+) J of ([\d.]+) MJ", text)
    _as_printed(run["energy_j"]["residual"], residual)
    _as_printed(run["energy_j"]["engine_work"] / 1e6, work)

    q_err, q_pct, c_err, c_pct = _figure(r"35 % grade is off by \+([\d.]+) km/h \(2nd order, \+([\d.]+) %\) "
                                         r"and \+([\d.]+) km/h \(3rd order, \+([\d.]+) %\)", text)
    row = next(r for r in char["sensitivity"]["slope_speeds_kmh"] if r["grade_pct"] == 35.0)
    _as_printed(row["quadratic_kmh"] - row["actual_kmh"], q_err)
    _as_printed(100 * (row["quadratic_kmh"] / row["actual_kmh"] - 1), q_pct)
    _as_printed(row["cubic_kmh"] - row["actual_kmh"], c_err)
    _as_printed(100 * (row["cubic_kmh"] / row["actual_kmh"] - 1), c_pct)


def test_readme_is_a_users_page_of_at_most_250_lines():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 250
