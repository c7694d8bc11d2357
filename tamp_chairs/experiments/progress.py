"""A plain-text progress bar with ETA on stderr (no dependency)."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress", "format_duration"]


def format_duration(seconds: float) -> str:
    """``h:mm:ss`` or ``m:ss`` of a duration [s]; ``--:--`` when unknown."""
    if seconds != seconds or seconds < 0 or seconds == float("inf"):
        return "--:--"
    s = round(seconds)
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Done / total, failures, elapsed time and ETA, redrawn in place (carriage return) on a
    terminal, or one line at most every ``interval_s`` [s] (and at the end) otherwise.

    Args:
        total: trials to run. stream: where to draw (default stderr). enabled: draw at all.
    """

    def __init__(
        self,
        total: int,
        *,
        stream: TextIO | None = None,
        enabled: bool = True,
        interval_s: float = 10.0,
        width: int = 24,
    ) -> None:
        self.total = total
        self.done = 0
        self.failed = 0
        self.errors = 0
        self.stream = stream or sys.stderr
        self.enabled = enabled and total > 0
        self.interval_s = interval_s
        self.width = width
        self._t0 = time.monotonic()
        self._last = -float("inf")
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._drawn = False

    def line(self) -> str:
        """The current status line."""
        elapsed = time.monotonic() - self._t0
        frac = self.done / self.total if self.total else 1.0
        eta = elapsed / self.done * (self.total - self.done) if self.done else float("nan")
        fill = round(frac * self.width)
        return (
            f"[{'#' * fill}{'-' * (self.width - fill)}] {self.done}/{self.total} "
            f"({frac:.0%}) failed {self.failed} errors {self.errors} | "
            f"{format_duration(elapsed)} elapsed, ETA {format_duration(eta)}"
        )

    def update(self, *, success: bool, error: bool) -> None:
        """Count one finished trial and redraw."""
        self.done += 1
        self.failed += 0 if success else 1
        self.errors += 1 if error else 0
        self.draw()

    def draw(self, force: bool = False) -> None:
        """Redraw (throttled off a terminal unless ``force`` or finished)."""
        if not self.enabled:
            return
        now = time.monotonic()
        if self._tty:
            self.stream.write("\r" + self.line())
        elif force or self.done == self.total or now - self._last >= self.interval_s:
            self.stream.write(self.line() + "\n")
        else:
            return
        self._last = now
        self._drawn = True
        self.stream.flush()

    def close(self) -> None:
        """End the bar's line."""
        if self.enabled and self._drawn and self._tty:
            self.stream.write("\n")
            self.stream.flush()
