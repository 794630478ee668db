"""Every example of every `--help` text runs, through the real ``trum`` console script.

The examples are data (``EXAMPLES`` of each command module, :mod:`trum_ros.cli.examples`);
the help texts are rendered from the same data, so what the help shows is what runs here,
with the example's quick options (fewer contact nodes, shorter runs). Each runs in a fresh
folder holding a link to the configs, so ``runs/...`` and ``config/...`` resolve as in a
checkout. Examples that need what this environment lacks (``ros2`` from ros2cli for
``ros2 run`` and ``ros2 topic pub``) stay in the help but are skipped here, with the reason.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from importlib import import_module
from pathlib import Path

import pytest

from trum_ros.cli import COMMANDS, EXAMPLES as TOP_EXAMPLES, build_parser
from trum_ros.cli.examples import Example
from trum_ros.cli.sweep import TEST_SCHEDULER

REPO = Path(__file__).resolve().parents[1]
#: The console script of this interpreter's environment (what a user's shell runs).
TRUM = Path(sys.executable).parent / "trum"
#: A run past this is a hung example, not a slow one.
TIMEOUT_S = 240
#: Seconds an until-stopped command keeps running after it reports it is up.
RUNNING_S = 1.0


def _all_examples() -> list[Example]:
    found, seen = [], set()
    modules = [import_module(f"trum_ros.cli.{name}") for name in dict.fromkeys(COMMANDS.values())]
    for item in [*TOP_EXAMPLES, *(e for m in modules for e in m.EXAMPLES)]:
        if isinstance(item, Example) and item.line not in seen:
            seen.add(item.line)
            found.append(item)
    return found


EXAMPLES = _all_examples()
#: Example line -> the folder it ran in: a needed example runs once and its files are copied.
_RAN: dict[str, Path] = {}


def _params() -> list:
    params = []
    for example in EXAMPLES:
        marks = [pytest.mark.skip(reason=f"needs {example.requires}, which this environment has not got")] \
            if example.requires else []
        params.append(pytest.param(example, id=example.line.split(" \\")[0][:80], marks=marks))
    return params


@pytest.fixture(scope="module")
def scheduler():
    """Address of a dask scheduler with one worker, started here, for ``--scheduler`` examples."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://",
                      dashboard_address=None) as cluster:
        yield cluster.scheduler_address


def _env() -> dict:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.setdefault("ROS_DOMAIN_ID", "66")
    # this checkout's trum_ros, whatever the working folder
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])])
    return env


def _run(example: Example, cwd: Path, request) -> subprocess.CompletedProcess:
    argv, redirect = example.test_argv()
    assert argv[0] == "trum", example.line
    if TEST_SCHEDULER in argv:
        argv[argv.index(TEST_SCHEDULER)] = request.getfixturevalue("scheduler")
    command = [str(TRUM), *argv[1:]]
    if not example.stop_on:
        proc = subprocess.run(command, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=TIMEOUT_S)
        if redirect is not None and proc.returncode == 0:
            (cwd / redirect).write_text(proc.stdout)
        return proc
    return _run_until_up(command, cwd, example.stop_on)


def _run_until_up(command: list[str], cwd: Path, ready: str) -> subprocess.CompletedProcess:
    """Start ``command``, wait for ``ready`` in its output, let it run, stop it with SIGINT."""
    proc = subprocess.Popen(command, cwd=cwd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    lines: list[str] = []
    up = threading.Event()

    def read() -> None:
        for line in proc.stdout:
            lines.append(line)
            if ready in line:
                up.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert up.wait(TIMEOUT_S), f"{ready!r} never appeared:\n{''.join(lines)}"
        time.sleep(RUNNING_S)
        assert proc.poll() is None, f"ended by itself:\n{''.join(lines)}"
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=TIMEOUT_S)
    finally:
        proc.kill()
        reader.join(timeout=10)
    return subprocess.CompletedProcess(command, proc.returncode, "".join(lines), "")


@pytest.mark.parametrize("example", _params())
def test_help_example_runs(example: Example, tmp_path, tmp_path_factory, request):
    (tmp_path / "config").symlink_to(REPO / "config")
    for needed in example.needs:
        if needed.line not in _RAN:
            folder = tmp_path_factory.mktemp("needed")
            (folder / "config").symlink_to(REPO / "config")
            proc = _run(needed, folder, request)
            assert proc.returncode == 0, f"{needed.line} (needed) exited {proc.returncode}:\n{proc.stdout}{proc.stderr}"
            _RAN[needed.line] = folder
        for output in needed.outputs():
            (tmp_path / output).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(_RAN[needed.line] / output, tmp_path / output)
    proc = _run(example, tmp_path, request)
    assert proc.returncode == 0, f"exited {proc.returncode}:\n{proc.stdout[-4000:]}{proc.stderr[-4000:]}"
    assert "Traceback" not in proc.stdout + proc.stderr
    for output in example.outputs():
        assert (tmp_path / output).exists(), f"{output} not written"
    _RAN[example.line] = tmp_path


def test_every_help_shows_its_examples():
    """The epilogs are rendered from the examples the test above runs."""
    parser = build_parser()
    subparsers = next(a for a in parser._actions if a.choices and "simulate" in a.choices).choices
    texts = {name: sub.format_help() for name, sub in subparsers.items()}
    texts["trum"] = parser.format_help()
    for name, module_name in COMMANDS.items():
        for example in import_module(f"trum_ros.cli.{module_name}").EXAMPLES:
            if isinstance(example, Example):
                assert example.line in texts[name], (name, example.line)
    assert all(example.line in texts["trum"] for example in TOP_EXAMPLES)
    assert sum(not example.requires for example in EXAMPLES) >= 20


def test_quick_options_replace_what_the_help_shows():
    example = Example("trum sweep cases --duration 0.03 --out runs/c > runs/c.txt", replace={"--duration": "0.003"},
                      quick=("--workers", "0"))
    assert example.test_argv() == (["trum", "sweep", "cases", "--duration", "0.003", "--out", "runs/c",
                                    "--workers", "0"], "runs/c.txt")
    assert example.outputs() == ["runs/c", "runs/c.txt"]
    with pytest.raises(ValueError, match="--seed"):
        Example("trum sweep cases", replace={"--seed": "1"}).test_argv()
