"""`trum record`: record ROS 2 topics into a rosbag2-compatible MCAP log."""

from __future__ import annotations

import argparse
import time

from trum_ros.cli.arguments import positive_float
from trum_ros.cli.examples import Example, render_epilog

HELP = "record ROS 2 topics (default: /trum, /diagnostics, /clock) into an MCAP log"
EXAMPLES = (
    Example("trum record -o runs/session.mcap", "everything under /trum, /diagnostics, /clock",
            quick=("--duration", "1")),
    Example("ros2 run trum_ros record -o runs/tip.mcap /trum/arm_tip /clock", requires="ros2cli"),
)
EPILOG = render_epilog(EXAMPLES, "Stop with Ctrl-C (or SIGTERM): the log is finished and indexed.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("topics", nargs="*", metavar="TOPIC",
                        help="topic names or prefixes (default: /trum /diagnostics /clock)")
    parser.add_argument("-o", "--output", default=None, metavar="FILE.mcap",
                        help="log to write (default: runs/record_<UTC time>.mcap)")
    parser.add_argument("--duration", type=positive_float, default=None, metavar="SECONDS",
                        help="stop after this much wall time (default: until stopped)")


def run(args: argparse.Namespace, ros_args: list[str] | None = None) -> int:
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from trum_ros.nodes.record import RecordNode
    from trum_ros.nodes.runtime import ros_session

    output = args.output or f"runs/record_{time.strftime('%Y%m%d_%H%M%S', time.gmtime())}.mcap"
    overrides = [Parameter("output", value=str(output))]
    if args.topics:
        overrides.append(Parameter("topics", value=list(args.topics)))
    with ros_session(ros_args) as shutdown:
        node = RecordNode(parameter_overrides=overrides)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        end = None if args.duration is None else time.monotonic() + args.duration
        try:
            while shutdown.running() and (end is None or time.monotonic() < end):
                executor.spin_once(timeout_sec=0.1)
        finally:
            node.close()
            print(f"wrote {node.output}: " + ", ".join(f"{t} {n}" for t, n in sorted(node.counts.items())))
            executor.remove_node(node)
            node.destroy_node()
    return 0
