"""Where the suite's cold time goes: every numba compilation, with the test that paid for it.

``PLASTICRL_COMPILE_LOG=/tmp/compile make test`` (with an empty kernel cache: ``XDG_CACHE_HOME`` pointing at an empty
folder) appends one CSV row per outermost compilation to ``/tmp/compile.<pid>.csv`` (one file per pytest worker):
the test (``PYTEST_CURRENT_TEST``), the compiled function's module and name, the argument types' digest and the
seconds it took, nested compilations (a kernel's callees) counted in their caller's. A kernel loaded from the disk
cache is not compiled and leaves no row. ``python -m tests.compile_log /tmp/compile`` sums them per test file and
per kernel.
"""

from __future__ import annotations

import csv
import hashlib
import os
import sys
import time
from pathlib import Path


def install(prefix: str) -> None:
    from numba.core import event

    out = Path(f"{prefix}.{os.getpid()}.csv")
    stack: list[float] = []

    class Compiles(event.Listener):
        def on_start(self, ev):
            stack.append(time.perf_counter())

        def on_end(self, ev):
            started = stack.pop()
            if stack:  # a callee: its time is its caller's
                return
            data = ev.data or {}
            fn = getattr(data.get("dispatcher"), "py_func", None)
            name = f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', '?')}"
            args = hashlib.sha1(str(data.get("args")).encode()).hexdigest()[:8]
            test = os.environ.get("PYTEST_CURRENT_TEST", "").rsplit(" ", 1)[0]
            new = not out.exists()
            with out.open("a", newline="") as fh:
                w = csv.writer(fh)
                if new:
                    w.writerow(["test", "function", "args", "seconds"])
                w.writerow([test, name, args, f"{time.perf_counter() - started:.3f}"])

    event.register("numba:compile", Compiles())


def summary(prefix: str) -> str:
    import pandas as pd

    files = sorted(Path(prefix).parent.glob(Path(prefix).name + ".*.csv"))
    df = pd.concat([pd.read_csv(f) for f in files], ignore_index=True)
    df["file"] = df["test"].str.split("::").str[0]
    lines = [f"{len(df)} compilations, {df['seconds'].sum():.0f} s in all", "", "per test file (s):",
             df.groupby("file")["seconds"].agg(["sum", "count"]).sort_values("sum", ascending=False).to_string(), "",
             "per kernel (s):",
             df.groupby("function")["seconds"].agg(["sum", "count"]).sort_values("sum", ascending=False).head(30).to_string()]
    return "\n".join(lines)


if __name__ == "__main__":
    print(summary(sys.argv[1]))
