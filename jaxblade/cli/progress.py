"""A small progress bar on stderr, for terminals only (never with output piped)."""

from __future__ import annotations

import contextlib
import sys
import time


class Progress:
    """``Progress(label, total)``; ``update(done, total)`` redraws; ``close()`` ends the
    line. Draws only when stderr is a TTY."""

    def __init__(self, label: str, total: int, stream=None, width: int = 30):
        self.label, self.total, self.width = label, max(int(total), 1), width
        self.stream = stream or sys.stderr
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.monotonic()
        self._drawn = False

    def update(self, done: int, total: int | None = None) -> None:
        if not self.enabled:
            return
        total = max(int(total or self.total), 1)
        frac = min(max(done / total, 0.0), 1.0)
        fill = int(round(frac * self.width))
        el = time.monotonic() - self.t0
        eta = el / frac - el if frac > 0 else float("nan")
        eta_s = f" eta {eta:5.0f} s" if frac > 0 and frac < 1 else ""
        self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (self.width - fill)}] {done}/{total} "
                          f"{el:5.0f} s{eta_s}   ")
        self.stream.flush()
        self._drawn = True

    def close(self) -> None:
        if self.enabled and self._drawn:
            self.stream.write("\n")
            self.stream.flush()


def add_progress_flag(p) -> None:
    """``--no-progress`` (there is no progress output either when stderr is not a terminal)."""
    p.add_argument("--no-progress", action="store_true",
                   help="no progress output on stderr (none either when stderr is not a terminal)")


def shows_progress(args) -> bool:
    """Whether a command shows its progress: stderr a terminal and no --no-progress."""
    return not getattr(args, "no_progress", False) and bool(getattr(sys.stderr, "isatty", lambda: False)())


@contextlib.contextmanager
def progress_bar(args, label: str, total: int = 1):
    """The ``progress(done, total)`` function to hand to the core (a :class:`Progress`
    bar's update), or None where :func:`shows_progress` says no; the bar's line is ended
    on exit, also on an error."""
    if not shows_progress(args):
        yield None
        return
    bar = Progress(label, total)
    try:
        yield bar.update
    finally:
        bar.close()
