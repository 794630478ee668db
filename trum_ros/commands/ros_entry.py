"""The `ros2 run trum_ros NAME` entry: a command's own options, then ``--ros-args``."""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
from types import ModuleType

from trum_ros.model.params import ParameterError


def ros_main(prog: str, command: ModuleType, argv: list[str] | None = None, **add_kwargs) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``) with ``command``'s options, ROS arguments
    removed, and run it with the ROS arguments passed on to ``rclpy.init``."""
    from rclpy.utilities import remove_ros_args

    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog=prog, description=command.HELP, epilog=command.EPILOG,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    command.add_arguments(parser, **add_kwargs)
    args = parser.parse_args(remove_ros_args(args=[prog, *argv])[1:])
    try:
        return command.run(args, ros_args=[prog, *argv])
    except ParameterError as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2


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
    return subprocess.Popen([sys.executable, "-c", "from trum_ros.nodes.sim import main; raise SystemExit(main())",
                             "--no-demo", "--no-status", *options], **popen)


def stop_process(process: subprocess.Popen, timeout_s: float = 10.0) -> None:
    """SIGINT (the node's own shutdown: a log is finished), then kill after ``timeout_s``."""
    process.send_signal(signal.SIGINT)
    try:
        process.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
