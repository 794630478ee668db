"""`trum replay`: publish an MCAP log's messages with their original timing."""

from __future__ import annotations

import argparse

from trum_ros.cli.arguments import UsageError, existing_file, nonnegative_float, positive_float
from trum_ros.cli.examples import Example, render_epilog

HELP = "replay an MCAP log on ROS 2 topics with its original timing"
#: A short log to replay (`trum record` writes the same kind).
SESSION = Example("trum simulate --model averaged --duration 0.05 --rate 1000 --out runs/session.mcap",
                  "or a log of `trum record`")
EXAMPLES = (
    SESSION,
    Example("trum replay runs/session.mcap", needs=(SESSION,)),
    Example("trum replay runs/session.mcap --rate 0.5 --loop --clock 100 --topics /trum/rotor", needs=(SESSION,),
            stop_on="looping"),
    Example("ros2 run trum_ros replay runs/session.mcap", "`ros2 bag play` reads the same files",
            requires="ros2cli"),
)
EPILOG = render_epilog(EXAMPLES)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", type=existing_file, metavar="FILE.mcap", help="log to replay")
    parser.add_argument("--rate", type=positive_float, default=None, help="speed factor (default 1)")
    parser.add_argument("--loop", action="store_true", default=None, help="start over at the end")
    parser.add_argument("--clock", type=positive_float, default=None, metavar="HZ",
                        help="publish /clock with the log's time at this rate")
    parser.add_argument("--topics", nargs="+", default=None, metavar="TOPIC",
                        help="replay only these topics or prefixes")
    parser.add_argument("--delay", type=nonnegative_float, default=None, metavar="SECONDS",
                        help="wait before the first message (lets subscribers connect)")


def run(args: argparse.Namespace, ros_args: list[str] | None = None) -> int:
    from mcap.exceptions import McapError
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from trum_ros.nodes.replay import ReplayNode
    from trum_ros.nodes.runtime import ros_session

    values = {"log": str(args.log), "rate": args.rate, "loop": args.loop, "clock_rate_Hz": args.clock,
              "topics": args.topics, "delay_s": args.delay}
    overrides = [Parameter(k, value=v) for k, v in values.items() if v is not None]
    # (the replay thread is stopped before the context goes: see ros_session)
    with ros_session(ros_args) as shutdown:
        try:
            node = ReplayNode(parameter_overrides=overrides)
        except (ValueError, OSError, McapError) as exc:
            raise UsageError(f"{args.log}: {exc}") from None
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            while shutdown.running() and not node.done.is_set():
                executor.spin_once(timeout_sec=0.1)
        finally:
            executor.remove_node(node)
            node.destroy_node()
    return 0
