"""A one-line progress display on stderr for long runs (training generations, testing trials)."""

import math
import sys
import time


_OPEN = [False]  # a progress line is on stderr without its newline


def end_line() -> None:
    """End an unfinished progress line, so that what is printed next starts a line of its own."""
    if _OPEN[0]:
        sys.stderr.write("\n")
        sys.stderr.flush()
        _OPEN[0] = False


class Progress:
    """``update(done)`` redraws ``what done/total  elapsed  ETA`` at most once a second (silent unless enabled)."""

    def __init__(self, what: str, total: int, enabled: bool = True):
        self.what, self.total, self.enabled = what, total, enabled and total > 0
        self.t0 = self.shown = time.perf_counter()

    def update(self, done: int, extra: str = "") -> None:
        now = time.perf_counter()
        if not self.enabled or (done < self.total and now - self.shown < 1.0):
            return
        self.shown = now
        el = now - self.t0
        eta = el / done * (self.total - done) if done else math.nan
        end = "\n" if done >= self.total else ""
        sys.stderr.write(f"\r{self.what} {done}/{self.total}  {el:7.1f} s  ETA {eta:7.1f} s  {extra}".rstrip() + " " * 4 + end)
        sys.stderr.flush()
        _OPEN[0] = not end
