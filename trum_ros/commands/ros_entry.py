"""The `ros2 run trum_ros NAME` entry: a command's own options, then ``--ros-args``."""

from __future__ import annotations

import argparse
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

