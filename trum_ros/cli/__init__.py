"""The `trum` command: one entry point, one subcommand per job."""

from __future__ import annotations

import argparse
import sys
from importlib import import_module

from trum_ros import __version__
from trum_ros.cli import bench, simulate
from trum_ros.cli.arguments import CommandParser, UsageError
from trum_ros.cli.examples import render_epilog
from trum_ros.model.params import ParameterError

#: subcommand name -> module in trum_ros.cli
COMMANDS = {"simulate": "simulate", "bench": "bench", "analyze": "analyze", "sweep": "sweep",
            "sim": "sim", "record": "record", "replay": "replay", "servo": "servo", "log": "log"}

EXAMPLES = (simulate.DEFAULT_RUN, bench.RESOLVED)
EPILOG = render_epilog(EXAMPLES, "Run `trum COMMAND --help` for each command's options and examples.")


def build_parser() -> argparse.ArgumentParser:
    parser = CommandParser(
        prog="trum", description="Virtual travelling-wave ultrasonic motor (TRUM) HDD actuator.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"trum_ros {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module_name in COMMANDS.items():
        module = import_module(f"trum_ros.cli.{module_name}")
        cmd = sub.add_parser(name, help=module.HELP, description=module.HELP, epilog=module.EPILOG,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(cmd)
        cmd.set_defaults(handler=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``trum`` with ``argv`` (default ``sys.argv[1:]``) and return its exit status.

    A bad argument or combination of arguments prints one line on stderr and returns 2.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a parse error already reported
        return exc.code if isinstance(exc.code, int) else 0
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return int(args.handler(args) or 0)
    except (ParameterError, UsageError, OSError) as exc:  # OSError: a path that cannot be read or written
        print(f"trum {args.command}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"trum {args.command}: interrupted", file=sys.stderr)
        return 130

