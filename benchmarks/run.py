"""``make bench``: every section in one run, figures as ratios measured side by side.

    .venv/bin/python benchmarks/run.py                     # all sections (a few minutes)
    .venv/bin/python benchmarks/run.py --quick             # smoke version
    .venv/bin/python benchmarks/run.py --sections trial population --json out.json

Each section is a module of this folder with ``run(args) -> dict``; all figures also go to
``outputs/bench/bench.json``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import platform
import time

from harness import ROOT

SECTIONS = ("trial", "population", "lanes", "paths", "memo", "sync", "abcd", "sarsa", "evolution", "gym", "deep")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    ap.add_argument("--quick", action="store_true", help="a smoke run: short timings")
    ap.add_argument("--numba-time", type=float, default=1.5, help="seconds of kernel timing per figure")
    ap.add_argument("--ref-time", type=float, default=3.0, help="seconds of plain-Python timing per figure")
    ap.add_argument("--pop-reps", type=int, default=5, help="interleaved 1-/2-thread repetitions")
    ap.add_argument("--reps", dest="lanes_reps", type=int, default=5, help="interleaved repetitions of the lanes section")
    ap.add_argument("--json", default=str(ROOT / "outputs" / "bench" / "bench.json"))
    args = ap.parse_args(argv)
    import numba

    meta = {"time": time.strftime("%Y-%m-%d %H:%M:%S"), "machine": platform.machine(), "cpus": os.cpu_count(),
            "numba": numba.__version__, "load_before": os.getloadavg(), "quick": args.quick}
    print(f"plasticrl bench  {meta['time']}  cpus {meta['cpus']}  numba {meta['numba']}  load {meta['load_before']}")
    results = {"meta": meta}
    for name in args.sections:
        t0 = time.perf_counter()
        print()
        results[name] = importlib.import_module(name).run(args)
        results[name]["section_s"] = time.perf_counter() - t0
    os.makedirs(os.path.dirname(args.json), exist_ok=True)
    with open(args.json, "w") as fh:
        json.dump(results, fh, indent=1, default=float)
    print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
