"""The ``ros2 run trum_ros NAME`` executables: a command's own options, then ``--ros-args``.

Each executable is the ``trum`` subcommand of the same name (``sim`` without the demo by
default); ROS arguments are removed before the command's options are parsed and passed
on to ``rclpy.init``. ``python -m trum_ros.cli.ros_entry NAME ...`` runs the same.
"""

from __future__ import annotations

import argparse
import signal
import sys
from importlib import import_module

from trum_ros.cli.arguments import CommandParser, UsageError
from trum_ros.model.params import ParameterError
from trum_ros.nodes.runtime import STOP_SIGNALS, exit_on_stop_signals

#: executable -> (module in trum_ros.cli, keyword arguments of its add_arguments)
EXECUTABLES = {
    "sim": ("sim", {"demo_default": False}),
    "record": ("record", {}),
    "replay": ("replay", {}),
    "servo": ("servo", {}),
}


def ros_main(prog: str, argv: list[str] | None = None) -> int:
    """Run executable ``prog`` with ``argv`` (default ``sys.argv[1:]``)."""
    exit_on_stop_signals()  # a stop while rclpy and the command load: nothing to finish yet
    from rclpy.utilities import remove_ros_args

    module_name, add_kwargs = EXECUTABLES[prog]
    command = import_module(f"trum_ros.cli.{module_name}")
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = CommandParser(prog=prog, description=command.HELP, epilog=command.EPILOG,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    command.add_arguments(parser, **add_kwargs)
    args = parser.parse_args(remove_ros_args(args=[prog, *argv])[1:])
    try:
        return command.run(args, ros_args=[prog, *argv])
    except (ParameterError, UsageError, OSError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    finally:
        for signum in STOP_SIGNALS:  # the nodes are closed: the rest of a stop's signals change nothing
            signal.signal(signum, signal.SIG_IGN)


def sim() -> int:
    """``ros2 run trum_ros sim``: the sim node, until stopped (``--demo`` plays the demo)."""
    return ros_main("sim")


def record() -> int:
    """``ros2 run trum_ros record [-o FILE] [TOPIC ...]``."""
    return ros_main("record")


def replay() -> int:
    """``ros2 run trum_ros replay LOG.mcap``."""
    return ros_main("replay")


def servo() -> int:
    """``ros2 run trum_ros servo``: the servo node over the sim's topics."""
    return ros_main("servo")


if __name__ == "__main__":
    if len(sys.argv) < 2 or sys.argv[1] not in EXECUTABLES:
        print(f"usage: python -m trum_ros.cli.ros_entry {{{','.join(EXECUTABLES)}}} [options]", file=sys.stderr)
        sys.exit(2)
    sys.exit(ros_main(sys.argv[1], sys.argv[2:]))
