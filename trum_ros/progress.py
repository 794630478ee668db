"""A progress line for long runs, on stderr."""

from __future__ import annotations

import sys
import time


class ProgressLine:
    """Prints ``label: done/total unit (pct) wall`` updates, at most every ``interval_s``.

    On a terminal the line rewrites itself; elsewhere (logs, CI) it prints a new line at
    each tenth of the run.
    """

    def __init__(self, label: str, unit_scale: float = 1e3, unit: str = "ms", interval_s: float = 0.5,
                 stream=None) -> None:
        self.label, self.unit_scale, self.unit, self.interval_s = label, unit_scale, unit, interval_s
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = time.perf_counter()
        self.last_print = -1.0
        self.last_decile = -1

    def __call__(self, done: float, total: float) -> None:
        now = time.perf_counter()
        fraction = done / total if total > 0 else 1.0
        decile = int(fraction * 10)
        if self.tty:
            if now - self.last_print < self.interval_s and done < total:
                return
        elif decile == self.last_decile and done < total:
            return
        self.last_print, self.last_decile = now, decile
        text = (f"{self.label}: {done * self.unit_scale:.1f}/{total * self.unit_scale:.1f} {self.unit} "
                f"({100 * fraction:.0f} %), wall {now - self.start:.1f} s")
        if self.tty:
            end = "\n" if done >= total else ""
            self.stream.write("\r" + text + end)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
