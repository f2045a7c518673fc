"""A small timing harness for ``make bench``: timers, machine load, tables, a section registry.

Every figure is work that really ran (``sum(steps) / wall`` after a warm-up call), printed beside this
process's CPU time over wall time and the CPUs that *other* processes kept busy meanwhile (from
``/proc/stat``), so that a timing taken on a loaded machine is recognisable as such. Targets are printed
as PASS/MISS for information: nothing here asserts on a timing.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
TASKS = ("mountain_car", "acrobot", "cart_pole", "ns_mountain_car")


def verdict(ok: bool | None) -> str:
    return "n/a" if ok is None else ("PASS" if ok else "MISS")


def rate(x: float | None) -> str:
    if x is None or not np.isfinite(x):
        return "-"
    return f"{x / 1e6:.2f} M" if x >= 1e6 else (f"{x / 1e3:.1f} k" if x >= 1e3 else f"{x:.0f}")


def loads(out: dict) -> str:
    """``load average before (..), after (..)`` of a section (``out["load_before"]``, and now: stored as ``load_after``)."""
    out["load_after"] = os.getloadavg()
    r = lambda t: tuple(round(x, 2) for x in t)  # noqa: E731
    return f"load average before {r(out['load_before'])}, after {r(out['load_after'])}"


def table(headers: list[str], rows: list[list], title: str) -> str:
    cells = [[str(c) for c in r] for r in rows]
    widths = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(headers)]
    fmt = lambda r: "  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths)))  # noqa: E731
    line = fmt(headers)
    return "\n".join([title, line, "-" * len(line)] + [fmt(r) for r in cells])


def _busy() -> float | None:
    """CPU-seconds the whole machine has been busy so far (None where /proc/stat is unavailable)."""
    try:
        with open("/proc/stat") as fh:
            f = [int(x) for x in fh.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    user, nice, system, idle, iowait, irq, softirq = (f + [0] * 7)[:7]
    return (user + nice + system + irq + softirq) / os.sysconf("SC_CLK_TCK")


class Measure:
    """Wall time, this process's CPU time, and the CPUs used by other processes, of a ``with`` block."""

    def __enter__(self):
        self.b0, self.w0, self.c0 = _busy(), time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall = time.perf_counter() - self.w0
        self.cpu = time.process_time() - self.c0
        b1 = _busy()
        self.others = None if self.b0 is None or b1 is None else max(0.0, (b1 - self.b0 - self.cpu) / max(self.wall, 1e-9))
        return False

    def record(self, steps: int) -> dict:
        return {"steps": int(steps), "wall_s": self.wall, "cpu_s": self.cpu, "steps_per_s": steps / max(self.wall, 1e-12),
                "other_cpus": self.others}


def timed(fn, budget: float, min_calls: int = 1) -> tuple[dict, list]:
    """Call ``fn(i) -> steps`` until ``budget`` seconds have passed; the record and every call's result."""
    results, steps = [], 0
    with Measure() as m:
        while len(results) < min_calls or time.perf_counter() - m.w0 < budget:
            results.append(fn(len(results)))
            steps += int(results[-1])
    return m.record(steps), results


def others(x) -> str:
    return "-" if x is None else f"{x:.2f}"


def set_threads(n: int) -> int:
    import numba

    n = max(1, min(int(n), int(numba.config.NUMBA_NUM_THREADS)))
    numba.set_num_threads(n)
    return n


def long_lived_rule(sim, n_candidates: int = 1000, episodes: int = 3, seed: int = 12345, max_abs_weight: float = 50.0):
    """A seeded U(-1, 1) Eq. 3 rule whose episodes are long (the timing is then of steps, not resets) and
    whose policy weights stay moderate (a rule that drives them to +-1e5 saturates tanh, which libm
    computes faster, and would flatter the kernel). Returns ``(weights, mean episode length)``."""
    cands = np.random.default_rng(seed).uniform(-1.0, 1.0, (n_candidates, sim.rule.n_weights))
    ro = sim.run(cands, 1, episodes, seed=0)
    length = ro.steps[:, 0, :].mean(axis=1)
    big = np.abs(np.nan_to_num(ro.final_weights, nan=np.inf)).max(axis=(1, 2, 3))
    ok = big <= max_abs_weight
    i = int(np.argmax(np.where(ok if ok.any() else np.isfinite(big), length, -1.0)))
    return cands[i].copy(), float(length[i])
