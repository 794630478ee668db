"""How the trum commands parse arguments and report bad ones: one line on stderr, exit 2.

Argument types check what a single value can check (a positive duration, an existing
file); :class:`UsageError` reports what only a combination of values shows. Either way
the user sees ``trum COMMAND: what is wrong`` and no traceback.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import NoReturn


class UsageError(ValueError):
    """A bad argument or combination of arguments, found after parsing."""


class CommandParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: ``PROG: message (see PROG --help)``."""

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(2)


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = _float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number")
    return value


def nonnegative_float(text: str) -> float:
    """A finite number >= 0."""
    value = _float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be zero or positive")
    return value


def finite_float(text: str) -> float:
    """A finite number."""
    return _float(text)


def nonnegative_int(text: str) -> int:
    """An integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be zero or positive")
    return value


def float_list(text: str) -> list[float]:
    """Comma-separated numbers, at least one."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers") from None
    if not values:
        raise argparse.ArgumentTypeError(f"{text!r} holds no number")
    return values


def existing_file(text: str) -> Path:
    """The path of a file that exists."""
    path = Path(text)
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    return path


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number")
    return value


def revolutions(text: str) -> int:
    """Spindle revolutions of track following: 0 (none) or at least 2 (the metrics take whole
    revolutions after the first)."""
    value = nonnegative_int(text)
    if value == 1:
        raise argparse.ArgumentTypeError("'1': track following needs 0 (none) or at least 2 revolutions")
    return value
