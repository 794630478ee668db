"""The examples of the `--help` texts as data: the help shows them, the test suite runs them.

Each command module lists its examples in ``EXAMPLES`` and renders its ``EPILOG`` from them
with :func:`render_epilog`; ``test/test_cli_examples.py`` runs every example through the
``trum`` console script, with the quick options of :class:`Example`, so a help text cannot
show a command line that does not work.
"""

from __future__ import annotations

import shlex
from collections.abc import Sequence
from dataclasses import dataclass, field

#: Options whose value is a file or folder a command writes (the test checks they appear).
OUTPUT_OPTIONS = ("--out", "-o", "--output", "--record", "--plots", "--report")

#: Comments after command lines up to this long line up in one column.
COMMENT_COLUMN = 64


@dataclass(frozen=True)
class Example:
    """One command line of a help text, and how the test suite runs it quickly.

    Parameters
    ----------
    line : str
        The command line as the help shows it; a ``\\`` at a line end continues it, and a
        final ``> FILE`` redirects its output.
    comment : str
        Shown after the line as ``# comment``.
    replace : dict
        Option -> value the test gives it instead of the shown one (smaller sizes); the
        option must appear in ``line``.
    quick : tuple of str
        Arguments the test appends (fewer contact nodes, a shorter run, ...).
    needs : tuple of Example
        Examples the test runs first in the same folder: they write the files this one reads.
    stop_on : str
        The command runs until stopped: once its output shows this text, the test stops
        it with SIGINT and expects exit status 0.
    requires : str
        What the test environment lacks to run it (e.g. ``ros2cli``); such an example is
        shown but not run.
    """

    line: str
    comment: str = ""
    replace: dict[str, str] = field(default_factory=dict)
    quick: tuple[str, ...] = ()
    needs: tuple["Example", ...] = ()
    stop_on: str = ""
    requires: str = ""

    def shown_argv(self) -> list[str]:
        """The shown command line split into arguments, redirection included."""
        return shlex.split(self.line.replace("\\\n", " "))

    def test_argv(self) -> tuple[list[str], str | None]:
        """The arguments the test runs (``replace`` and ``quick`` applied) and the file its
        output is redirected to (None: none).

        Raises
        ------
        ValueError
            A ``replace`` option that the line does not hold.
        """
        argv = self.shown_argv()
        redirect = None
        if len(argv) >= 2 and argv[-2] == ">":
            argv, redirect = argv[:-2], argv[-1]
        for option, value in self.replace.items():
            if option not in argv:
                raise ValueError(f"{self.line!r} has no {option} to replace")
            argv[argv.index(option) + 1] = value
        return argv + list(self.quick), redirect

    def outputs(self) -> list[str]:
        """Files and folders the test run writes (values of :data:`OUTPUT_OPTIONS`, the redirect)."""
        argv, redirect = self.test_argv()
        found = [argv[k + 1] for k, arg in enumerate(argv[:-1]) if arg in OUTPUT_OPTIONS]
        return found + ([redirect] if redirect else [])

    def render(self, width: int) -> str:
        """The help text line(s): the command, then the comment in a column of ``width``."""
        if not self.comment:
            return f"  {self.line}"
        last = self.line.rsplit("\n", 1)[-1]
        pad = max(2, width - len(last))
        return f"  {self.line}{' ' * pad}# {self.comment}"


def render_epilog(items: Sequence[Example | str], footer: str = "") -> str:
    """The epilog of a help text: ``examples:``, each example (a ``str`` item is a heading
    line shown as ``# heading``), then ``footer``."""
    examples = [item for item in items if isinstance(item, Example)]
    commented = [len(e.line.rsplit("\n", 1)[-1]) for e in examples if e.comment]
    width = max([n for n in commented if n + 2 <= COMMENT_COLUMN], default=0) + 2
    lines = ["examples:" if len(examples) > 1 else "example:"]
    for item in items:
        lines.append(f"  # {item}" if isinstance(item, str) else item.render(width))
    return "\n".join(lines) + "\n" + (footer.rstrip("\n") + "\n" if footer else "")
