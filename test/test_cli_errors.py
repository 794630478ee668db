"""A bad argument or combination of arguments: one line on stderr, exit status 2, no traceback.

Each case fails before any model run or ROS node starts, so the cases run in process
through :func:`trum_ros.cli.main`; the last tests go through the installed scripts.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from trum_ros.cli import main

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent

#: (arguments, a piece of the expected message)
BAD = [
    (["nope"], "invalid choice: 'nope'"),
    (["simulate", "--out", "x.mcap"], "required: --duration"),
    (["simulate", "--duration", "-1", "--out", "x.mcap"], "'-1' must be a positive number"),
    (["simulate", "--duration", "nan", "--out", "x.mcap"], "must be a finite number"),
    (["simulate", "--duration", "0.001", "--out", "x.mcap", "--config", "missing.yaml"], "missing.yaml"),
    (["simulate", "--duration", "0.001", "--out", "x.mcap", "--set", "spring.preload_N"], "section.key=value"),
    (["simulate", "--duration", "0.001", "--out", "x.mcap", "--set", "spring.nope=1"], "nope"),
    (["simulate", "--duration", "0.001", "--out", "x.mcap", "--set", "spring.preload_N=abc"], "must be a number"),
    (["simulate", "--duration", "0.001", "--out", "x.mcap", "--waveform-batch", "-1"], "zero or positive"),
    (["simulate", "--duration", "0.001", "--out", "x.mcap", "--model", "fast"], "invalid choice: 'fast'"),
    (["bench"], "required: model"),
    (["bench", "resolved", "--numba-ms", "-1"], "must be a positive number"),
    (["bench", "averaged", "--set", "x=1"], "section.key"),
    (["analyze", "missing.mcap"], "missing.mcap: no such file"),
    (["analyze", "{not_mcap}"], "not a readable MCAP log"),
    (["analyze", "{not_mcap}", "--start", "-1"], "zero or positive"),
    (["sweep", "cases", "--out", "{tmp}", "--workers", "0", "--duration", "0.005"], "ripple band"),
    (["sweep", "cases", "--out", "{tmp}", "--workers", "0", "--duration", "0.01", "--settle", "0.0099"],
     "ripple band"),
    (["sweep", "speed-torque", "--out", "{tmp}", "--workers", "0", "--vary", "nope"], "give --values"),
    (["sweep", "speed-torque", "--out", "{tmp}", "--workers", "0", "--vary", "nope", "--values", "1"],
     "unknown parameter nope"),
    (["sweep", "speed-torque", "--out", "{tmp}", "--workers", "0", "--values", "1,x"], "numbers separated"),
    (["sweep", "speed-torque", "--out", "{tmp}", "--workers", "0", "--values", "-1"], "outside the allowed range"),
    (["sweep", "speed-torque", "--out", "{tmp}", "--workers", "0", "--speeds", "1"], "at least 2"),
    (["sweep", "speed-torque", "--out", "{tmp}", "--workers", "1", "--scheduler", "tcp://127.0.0.1:1"],
     "not allowed with argument --workers"),
    (["sweep", "monte-carlo", "--out", "{tmp}", "--workers", "0", "--samples", "0"], "at least 1"),
    (["sweep", "monte-carlo", "--out", "{tmp}", "--workers", "0", "--dist", "nope.x=normal:0:1"],
     "unknown parameter nope.x"),
    (["sweep", "monte-carlo", "--out", "{tmp}", "--workers", "-1"], "zero or positive"),
    (["sweep", "cases", "--out", "{tmp}", "--workers", "0", "--config", "x.yaml"], "--set, not --config"),
    (["sweep", "uncertainty", "--out", "{tmp}", "--workers", "0", "--cases", "case1,case9"], "choose from case1"),
    (["sweep", "uncertainty", "--out", "{tmp}", "--workers", "0", "--samples", "0"], "at least 1"),
    (["sim", "--model", "x"], "invalid choice: 'x'"),
    (["sim", "--record", "a.mcap", "--no-record"], "not allowed with argument --record"),
    (["sim", "--publish-rate", "0"], "must be a positive number"),
    (["sim", "--config", "missing.yaml"], "missing.yaml"),
    (["record", "--duration", "-1"], "must be a positive number"),
    (["replay", "missing.mcap"], "no such file"),
    (["replay", "{not_mcap}", "--rate", "0"], "must be a positive number"),
    (["servo", "--in-process", "--revolutions", "1"], "0 (none) or at least 2"),
    (["servo", "--in-process", "--seeks", "1,x"], "comma-separated list of numbers"),
    (["servo", "--in-process", "--seeks", ","], "holds no number"),
    (["servo", "--in-process", "--with-sim"], "not allowed with argument --in-process"),
    (["servo", "--in-process", "--dwell", "-1"], "zero or positive"),
    (["servo", "--in-process", "--set", "x.y=1"], "unknown key x"),
]


@pytest.mark.parametrize("argv, message", BAD, ids=[" ".join(argv) for argv, _ in BAD])
def test_bad_input_is_one_line_and_exit_2(argv, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "not.mcap").write_text("not an MCAP file\n")
    argv = [a.format(tmp=tmp_path / "out", not_mcap=tmp_path / "not.mcap") for a in argv]
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], captured.err
    assert lines[0].startswith("trum"), lines[0]
    assert "Traceback" not in captured.out + captured.err


def _script(name: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.setdefault("ROS_DOMAIN_ID", "66")
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])])
    return subprocess.run([str(BIN / name), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def test_sweep_cases_too_short_through_the_script(tmp_path):
    proc = _script("trum", "sweep", "cases", "--duration", "0.005", "--out", "runs/cases", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [proc.stderr.strip()] and "ripple band" in proc.stderr


@pytest.mark.parametrize("name, args, message", [
    ("trum", ("replay", "{not_mcap}"), "trum replay: "),
    ("replay", ("{not_mcap}",), "replay: "),
    ("sim", ("--publish-rate", "-1"), "sim: argument --publish-rate"),
])
def test_node_commands_reject_bad_input_in_one_line(name, args, message, tmp_path):
    """These start rclpy before they can tell, so they run in a process of their own."""
    pytest.importorskip("rclpy")
    (tmp_path / "not.mcap").write_text("not an MCAP file\n")
    proc = _script(name, *(a.format(not_mcap=tmp_path / "not.mcap") for a in args), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(message), proc.stderr
