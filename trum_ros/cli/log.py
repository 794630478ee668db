"""`trum log`: work on MCAP logs (``recover``: make a killed recording a finished log)."""

from __future__ import annotations

import argparse

from trum_ros.cli.arguments import UsageError
from trum_ros.cli.examples import Example, render_epilog
from trum_ros.cli.record import EXAMPLES as RECORD_EXAMPLES

HELP = "work on MCAP logs: `trum log recover FILE` makes the log of a killed recorder readable by every reader"
EXAMPLES = (
    Example("trum log recover runs/session.mcap", "in place (a finished log: the same content rewritten)",
            needs=(RECORD_EXAMPLES[0],)),
    Example("trum log recover runs/session.mcap -o runs/session_fixed.mcap", needs=(RECORD_EXAMPLES[0],)),
)
EPILOG = render_epilog(
    EXAMPLES, "A recorder killed (kill -9, a crash) leaves a log without summary or indexes that rosbags and\n"
              "`ros2 bag` reject; `recover` keeps every complete chunk (all but about the last second).")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    recover = sub.add_parser("recover", help="rewrite a log, cut short or finished, as a finished, indexed log",
                             description="Rewrite an MCAP log, cut short or finished, as a finished, indexed "
                                         "rosbag2 log.", epilog=EPILOG,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
    recover.add_argument("file", metavar="FILE", help="the MCAP log")
    recover.add_argument("-o", "--output", default=None, metavar="OUT.mcap",
                         help="write here (default: replace FILE, through a temporary file)")


def run(args: argparse.Namespace) -> int:
    from trum_ros.io.recover import NotMcapError, recover

    try:
        result = recover(args.file, args.output)
    except NotMcapError as exc:
        raise UsageError(str(exc)) from None
    lost = f"; {result.dropped_bytes} bytes of an unfinished chunk dropped" if result.dropped_bytes else ""
    print(f"wrote {result.path}: {result.messages} messages on {result.topics} topics, finished and indexed{lost}")
    return 0
