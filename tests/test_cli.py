"""The ``tcenv`` command line."""

import json
import subprocess
import sys

import pytest

from tcenv.cli import main

SUBCOMMANDS = ["characteristics", "presets", "simulate", "bench", "train"]


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_help_of_each_subcommand(sub, capsys):
    with pytest.raises(SystemExit) as exc:
        main([sub, "--help"])
    assert exc.value.code == 0
    assert "usage: tcenv" in capsys.readouterr().out


def test_console_script_entry_point():
    out = subprocess.run([sys.executable, "-m", "tcenv", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.startswith("tcenv ")


def test_characteristics_writes_figures_and_json(tmp_path, capsys):
    assert main(["characteristics", "--preset", "paper-14t", "--out", str(tmp_path), "--grades", "20", "35"]) == 0
    data = json.loads((tmp_path / "characteristics.json").read_text())
    assert data["preset"] == "paper-14t"
    for name in data["figures"]:
        png = tmp_path / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data["figures"]) >= 8
    assert abs(data["converter"]["stall_speed_over_rated"] - 0.8) < 0.01
    assert "paper: 0.52 km/h" in capsys.readouterr().out


def test_presets_lists_and_bad_preset_is_a_clear_error(capsys):
    assert main(["presets"]) == 0
    assert "paper-14t" in capsys.readouterr().out
    assert main(["presets", "paper-14t"]) == 0
    assert "paper:" in capsys.readouterr().out
    assert main(["characteristics", "--preset", "nope"]) == 2
    assert "not found" in capsys.readouterr().err


def test_simulate_paper_run_writes_trace_and_json(tmp_path, capsys):
    assert main(["simulate", "--preset", "paper-14t", "--schedule", "paper", "--target-kmh", "65",
                 "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "run.json").read_text())
    assert data["end_reason"] == "target"
    assert 0 < data["time_0_20_kmh_s"] < data["time_0_40_kmh_s"] < data["time_0_60_kmh_s"] < data["time_to_target_s"]
    assert abs(data["energy_j"]["residual_relative"]) < 5e-3
    assert (tmp_path / "trace.png").read_bytes()[:4] == b"\x89PNG"
    assert "0-60" in capsys.readouterr().out.replace("time_0_60_kmh_s", "0-60")


def test_bench_with_a_bad_policy_fails_before_running(capsys):
    assert main(["bench", "--policies", "paper,papr", "--no-progress"]) == 2
    assert "policy 'papr' is unknown" in capsys.readouterr().err
