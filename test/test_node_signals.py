"""Stopping is clean: SIGINT (once or twice in quick succession, as ``ros2 launch`` sends it
to a process group) and SIGTERM finish the log and exit 0, also while the node starts."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import node_helpers  # noqa: F401  (a ROS domain of this test's own, inherited by the processes)
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from trum_ros.cli.sim import READY

#: the first thing the sim node logs, while it starts: its model kernels are being prepared
STARTING = "preparing the"
SIGNALS = {"two SIGINTs": (signal.SIGINT, signal.SIGINT), "SIGTERM": (signal.SIGTERM,),
           "SIGINT and SIGTERM": (signal.SIGINT, signal.SIGTERM)}


class Process:
    """A command in a process group of its own, its stderr and stdout read on a thread."""

    def __init__(self, args: list[str]) -> None:
        self.lines: list[str] = []
        self._seen = threading.Condition()
        self.proc = subprocess.Popen([sys.executable, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, start_new_session=True)
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            with self._seen:
                self.lines.append(line)
                self._seen.notify_all()

    def wait_for_line(self, text: str, timeout_s: float = 240.0) -> None:
        with self._seen:
            if not self._seen.wait_for(lambda: any(text in line for line in self.lines) or self.proc.poll() is not None,
                                       timeout=timeout_s):
                raise AssertionError(f"no line with {text!r} within {timeout_s} s:\n{self.output()}")
        assert any(text in line for line in self.lines), f"ended before {text!r}:\n{self.output()}"

    def signal_group(self, signums: tuple[int, ...]) -> None:
        """The signals to the whole process group, one right after the other."""
        for signum in signums:
            os.killpg(self.proc.pid, signum)

    def finish(self, timeout_s: float = 60.0) -> int:
        try:
            return self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
            raise AssertionError(f"still running {timeout_s} s after the signal:\n{self.output()}") from None

    def output(self) -> str:
        return "".join(self.lines)


def assert_log_whole(path: Path, topic: str) -> None:
    """The log has its summary (it was finished) and rosbags reads every message of ``topic``."""
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None, f"{path} has no summary"
        counted = sum(summary.statistics.channel_message_counts.values())
        assert counted == sum(1 for _ in reader.iter_messages())
    with AnyReader([path]) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        assert connections, f"no {topic} in {path}"
        assert sum(1 for _ in reader.messages(connections=connections)) > 0


def sim(record: Path) -> Process:
    return Process(["-m", "trum_ros.cli.ros_entry", "sim", "--no-status", "--timing", "fast",
                    "--record", str(record)])


@pytest.mark.parametrize("signums", SIGNALS.values(), ids=SIGNALS.keys())
def test_sim_stops_cleanly_once_up(tmp_path, signums):
    record = tmp_path / "sim.mcap"
    process = sim(record)
    process.wait_for_line(READY)
    process.signal_group(signums)
    assert process.finish() == 0, process.output()
    assert "Traceback" not in process.output()
    assert_log_whole(record, "/trum/rotor/pose")


def test_trum_sim_stops_cleanly(tmp_path):
    """``trum sim`` (the other entry) too, with the signals to the process alone."""
    record = tmp_path / "sim.mcap"
    process = Process(["-m", "trum_ros.cli", "sim", "--no-demo", "--timing", "fast", "--record", str(record)])
    process.wait_for_line(READY)
    process.proc.send_signal(signal.SIGINT)
    process.proc.send_signal(signal.SIGINT)
    assert process.finish() == 0, process.output()
    assert_log_whole(record, "/trum/rotor/pose")


@pytest.mark.parametrize("signums", [(signal.SIGINT, signal.SIGINT), (signal.SIGTERM,)], ids=["SIGINTs", "SIGTERM"])
def test_sim_stops_cleanly_while_starting(tmp_path, signums):
    """Signalled while it prepares its model: no traceback, exit 0, and a log only if whole."""
    record = tmp_path / "sim.mcap"
    process = sim(record)
    process.wait_for_line(STARTING)
    process.signal_group(signums)
    assert process.finish() == 0, process.output()
    assert "Traceback" not in process.output()
    if record.exists():
        assert_log_whole(record, "/trum/rotor/pose")


def test_sim_stops_cleanly_while_loading():
    """Signalled as soon as the executable has its handlers (before rclpy and the node's
    modules load): exit 0. (Python's own start-up, before any of the package's code runs,
    is out of reach.)"""
    process = Process(["-c", "import os, signal, sys\n"
                             "from trum_ros.cli import ros_entry\n"
                             "installed = ros_entry.exit_on_stop_signals\n"
                             "ros_entry.exit_on_stop_signals = lambda: (installed(), os.kill(os.getpid(), signal.SIGINT))\n"
                             "sys.argv[1:] = ['sim', '--no-status']\n"
                             "sys.exit(ros_entry.sim())"])
    assert process.finish() == 0, process.output()
    assert "Traceback" not in process.output()


@pytest.mark.parametrize("signums", [(signal.SIGINT, signal.SIGINT), (signal.SIGTERM,)], ids=["SIGINTs", "SIGTERM"])
def test_record_node_stops_cleanly(tmp_path, signums):
    """The record node beside a sim: two SIGINTs (or SIGTERM) finish its file too."""
    sim_log = tmp_path / "sim.mcap"
    output = tmp_path / "record.mcap"
    sim_process = sim(sim_log)
    try:
        sim_process.wait_for_line(READY)
        recorder = Process(["-m", "trum_ros.cli.ros_entry", "record", "-o", str(output), "/trum/joint_states"])
        recorder.wait_for_line("recording /trum/joint_states (sensor_msgs/msg/JointState)")
        time.sleep(1.0)  # some messages
        recorder.signal_group(signums)
        assert recorder.finish() == 0, recorder.output()
        assert "Traceback" not in recorder.output()
        assert_log_whole(output, "/trum/joint_states")
    finally:
        sim_process.signal_group((signal.SIGINT,))
        sim_process.finish()
