"""ROS 2 runtime helpers shared by the nodes, the command line and the tools."""

from __future__ import annotations

import signal
import subprocess
import sys


def fast_executor():
    """rclpy's events executor where there is one (Jazzy: experimental), else the
    single-threaded one. The single-threaded executor rebuilds its wait set in Python for
    every callback: at 500–1000 commands per second the sim node's executor thread then holds
    the interpreter lock so much that the simulation thread falls 50 ms behind real time
    (measured with 2 ms periods; with the events executor the lag stays at ≈ 3 ms)."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor()
    return EventsExecutor()


def sim_process(options: list[str], **popen) -> subprocess.Popen:
    """``ros2 run trum_ros sim --no-demo --no-status OPTIONS`` in a process of its own
    (``OPTIONS`` may end in ``--ros-args ...``); ``popen`` goes to :class:`subprocess.Popen`."""
    return subprocess.Popen([sys.executable, "-m", "trum_ros.cli.ros_entry", "sim",
                             "--no-demo", "--no-status", *options], **popen)


def stop_process(process: subprocess.Popen, timeout_s: float = 10.0) -> None:
    """SIGINT (the node's own shutdown: a log is finished), then kill after ``timeout_s``."""
    process.send_signal(signal.SIGINT)
    try:
        process.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
