"""A plain-text progress bar on stderr (no third-party dependency).

On a terminal the bar redraws in place; otherwise (a log file, CI) it prints one
line per tenth of the work so logs stay short.
"""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import TextIO


class ProgressBar:
    """``with ProgressBar("fig3a", 50) as bar: ... bar.advance()``."""

    def __init__(
        self,
        label: str,
        total: int,
        stream: TextIO | None = None,
        width: int = 30,
        enabled: bool = True,
    ) -> None:
        if total < 1:
            raise ValueError(f"progress total must be >= 1, got {total}")
        self.label = label
        self.total = int(total)
        self.stream = stream if stream is not None else sys.stderr
        self.width = int(width)
        self.enabled = bool(enabled)
        self.done = 0
        self._start = time.perf_counter()
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_tenth = -1

    def _line(self) -> str:
        frac = self.done / self.total
        filled = round(frac * self.width)
        bar = "#" * filled + "-" * (self.width - filled)
        elapsed = time.perf_counter() - self._start
        eta = elapsed / frac - elapsed if self.done else float("nan")
        eta_txt = f"eta {eta:5.0f}s" if self.done else "eta    ?s"
        return (
            f"{self.label:>14s} |{bar}| {self.done:4d}/{self.total:<4d} "
            f"{elapsed:6.1f}s {eta_txt}"
        )

    def advance(self, n: int = 1) -> None:
        """Mark n more units of work done and redraw."""
        self.done = min(self.total, self.done + int(n))
        if not self.enabled:
            return
        if self._tty:
            self.stream.write("\r" + self._line())
            self.stream.flush()
            return
        tenth = (10 * self.done) // self.total
        if tenth > max(self._last_tenth, 0):
            self._last_tenth = tenth
            self.stream.write(self._line() + "\n")
            self.stream.flush()

    def __enter__(self) -> ProgressBar:
        if self.enabled and self._tty:
            self.stream.write(self._line())
            self.stream.flush()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self.enabled and self._tty:
            self.stream.write("\n")
            self.stream.flush()
