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
