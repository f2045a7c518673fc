"""Section ``lanes``: the population kernel vectorised across trials (issue 13), against the scalar kernel.

``fast`` is the lanes kernel under the portable math (lanes_fast; ``evaluation.math=portable``), set beside the
scalar kernel under the same math (``scalar_portable``), with which it is byte-identical.

Workload (the issue's): 200 rules U(-1, 1) x 1 trial x 10 episodes, Eq. 3, partial observability, on
mountain car, acrobot, cart pole and NS mountain car. Per task, ONE thread: the scalar
``population_kernel`` and the lanes kernel at 4 / 8 / 16 lanes, exact and ``fast``, called in turn
(interleaved, so that the machine's load hits all alike); each figure is the median over repetitions of
population steps/s, each ratio the median of the per-repetition ratios to the scalar kernel. "same" says
whether the exact lanes kernel's returns, steps, final weights and tie logs are byte-identical to the
scalar kernel's. Then the 2-thread scaling of the lanes kernel (8 lanes) on mountain car, interleaved
with its 1-thread run. Targets (PASS/MISS, information only): at 8 lanes issue 21's per task
(:data:`TARGETS_8`); at 4 and 16 lanes on mountain car lanes >= 1.6x, lanes_fast >= 2.5x the scalar kernel
per core.

    .venv/bin/python benchmarks/lanes.py [--quick] [--reps N] [--json out.json]
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import TASKS, others, rate, set_threads, table, timed, verdict  # noqa: E402

TARGET_LANES = 1.6  # mountain car, lanes / scalar, one thread
TARGET_FAST = 2.5  # mountain car, lanes_fast / scalar, one thread
WIDTHS = (4, 8, 16)
#: Issue 21's must-hold at 8 lanes, per task: (exact lanes, lanes_fast) / the scalar kernel under libm, one thread
#: (the ratios main had when the issue was filed, on the CPU of that session).
TARGETS_8 = {"mountain_car": (2.8, 4.8), "acrobot": (1.46, 3.8), "cart_pole": (1.5, 3.7), "ns_mountain_car": (2.7, 4.6)}


def _workload(name: str, n_rules: int, seed: int = 0):
    import plasticrl
    from plasticrl.engine.simulate import Simulator

    sim = Simulator(plasticrl.make_task(name))
    X = np.random.default_rng(seed).uniform(-1.0, 1.0, (n_rules, sim.rule.n_weights))
    return sim, X


def _caller(kernel, sim, X, E: int):
    """``fn(i) -> steps``: one population evaluation (every rule, one trial, E episodes) with seed ``i``."""
    from plasticrl.engine.simulate import job_list, new_outputs

    J = X.shape[0]
    rows = np.arange(J, dtype=np.int64)
    jobs = job_list(rows, rows, np.zeros(J, dtype=np.int64))
    last = {}

    def fn(i):
        out = new_outputs(J, E, sim.n_synapses, sim.max_ties)
        kernel(sim.task_params, sim.rule_params, X, jobs, E, np.uint64(1 + i), out)
        last["out"] = out
        return int(out[1].sum())

    fn.last = last
    return fn


def _same(a, b) -> bool:
    return all(x.tobytes() == y.tobytes() for x, y in zip(a, b))


def run(args) -> dict:
    from plasticrl.engine.lanes import lanes_kernel
    from plasticrl.engine.simulate import population_kernel

    quick = bool(getattr(args, "quick", False))
    reps = 2 if quick else int(getattr(args, "lanes_reps", 0) or getattr(args, "pop_reps", 5) or 5)
    n_rules = 50 if quick else 200
    E = 10
    budget = 0.05 if quick else 0.25  # per call: at least one whole population evaluation
    out = {"load_before": os.getloadavg(), "reps": reps, "rules": n_rules, "episodes": E}
    rows, mc_ratio = [], {}
    for name in TASKS:
        sim, X = _workload(name, n_rules)
        variants = {"scalar": population_kernel(sim.spec), "scalar_portable": population_kernel(sim.spec, "portable")}
        for L in WIDTHS:
            variants[f"lanes{L}"] = lanes_kernel(sim.spec, L)
        for L in WIDTHS:
            variants[f"fast{L}"] = lanes_kernel(sim.spec, L, fast=True)
        set_threads(1)
        fns = {k: _caller(v, sim, X, E) for k, v in variants.items()}
        for fn in fns.values():  # warm-up (compile or load from the cache) and the identity check
            fn(0)
        ref, pref = fns["scalar"].last["out"], fns["scalar_portable"].last["out"]
        # the exact lanes against the scalar kernel; the fast lanes (the portable math) against the portable scalar
        same = {k: _same(pref if k.startswith("fast") or k == "scalar_portable" else ref, fn.last["out"])
                for k, fn in fns.items()}
        fast_diff = {k: float(np.mean(fn.last["out"][1].sum(axis=1) != ref[1].sum(axis=1))) for k, fn in fns.items()}
        recs = {k: [] for k in fns}
        for i in range(reps):  # interleaved
            for k, fn in fns.items():
                rec, _ = timed(lambda j: fn(1 + i), budget)
                recs[k].append(rec)
        sps = {k: float(np.median([r["steps_per_s"] for r in v])) for k, v in recs.items()}
        ratio = {k: float(np.median([r["steps_per_s"] / s["steps_per_s"] for r, s in zip(recs[k], recs["scalar"])]))
                 for k in recs}
        ratio_p = {k: float(np.median([r["steps_per_s"] / s["steps_per_s"]
                                       for r, s in zip(recs[k], recs["scalar_portable"])])) for k in recs}
        oth = float(np.median([r["other_cpus"] or 0.0 for v in recs.values() for r in v]))
        out[name] = {"steps_per_s": sps, "ratio": ratio, "ratio_portable": ratio_p, "same": same,
                     "fast_trials_differing": fast_diff,
                     "other_cpus": oth, "steps": int(ref[1].sum())}
        for k in fns:
            target = None
            if k in ("lanes8", "fast8") and name in TARGETS_8:
                target = TARGETS_8[name][k == "fast8"]
                out.setdefault("targets_8", {})[f"{name}_{k}"] = bool(ratio[k] >= target)
            elif name == "mountain_car" and k.startswith("lanes"):
                target = TARGET_LANES
            elif name == "mountain_car" and k.startswith("fast"):
                target = TARGET_FAST
            note = "same" if same[k] else "NO"
            if k.startswith("fast") or k == "scalar_portable":
                note += f" as scalar_portable; {fast_diff[k]:.0%} trials differ from libm's"
            portable = k.startswith("fast") or k == "scalar_portable"
            rows.append([name if k == "scalar" else "", k, rate(sps[k]), f"{ratio[k]:.2f}x",
                         f"{ratio_p[k]:.2f}x" if portable else "", note, others(oth),
                         verdict(None if target is None else ratio[k] >= target)])
        if name == "mountain_car":
            mc_ratio = ratio
    print(table(["task", "kernel", "steps/s/core", "vs scalar", "vs scalar_portable", "identical", "others", "target"], rows,
                f"lanes: {n_rules} rules U(-1,1) x 1 trial x {E} episodes, Eq. 3, partial observability, 1 thread "
                f"(median of {reps} interleaved repetitions)"))
    print("  targets at 8 lanes (issue 21: main's ratios when it was filed, on that session's CPU), vs scalar: "
          + "; ".join(f"{t} {a}x / fast {b}x" for t, (a, b) in TARGETS_8.items()))
    print(f"  targets on mountain car at 4 and 16 lanes: lanes >= {TARGET_LANES}x, lanes_fast >= {TARGET_FAST}x the scalar kernel per core;"
          f" load average before {tuple(round(x, 2) for x in out['load_before'])}, after {tuple(round(x, 2) for x in os.getloadavg())}")

    # 2-thread scaling of the lanes kernel on mountain car
    sim, X = _workload("mountain_car", n_rules)
    lk, sk = _caller(lanes_kernel(sim.spec, 8), sim, X, E), _caller(population_kernel(sim.spec), sim, X, E)
    scal = {("lanes8", 1): [], ("lanes8", 2): [], ("scalar", 1): [], ("scalar", 2): []}
    for n in (1, 2):
        set_threads(n)
        lk(0)
        sk(0)
    for i in range(reps):
        for (k, n) in scal:
            set_threads(n)
            rec, _ = timed(lambda j: (lk if k == "lanes8" else sk)(1 + i), budget)
            scal[(k, n)].append(rec)
    set_threads(1)
    med = {key: float(np.median([r["steps_per_s"] for r in v])) for key, v in scal.items()}
    per_cpu = {key: float(np.median([r["steps"] / max(r["cpu_s"], 1e-9) for r in v])) for key, v in scal.items()}
    srows = [[k, str(n), rate(med[(k, n)]), rate(per_cpu[(k, n)]),
              others(float(np.median([r["other_cpus"] or 0 for r in scal[(k, n)]]))),
              f"{med[(k, 2)] / med[(k, 1)]:.2f}x" if n == 2 else "",
              f"{per_cpu[(k, 2)] / per_cpu[(k, 1)]:.2f}" if n == 2 else ""] for (k, n) in scal]
    print(table(["kernel", "threads", "steps/s", "steps/cpu-s", "others", "2-thread speed-up", "cpu efficiency"], srows,
                "lanes: 2-thread scaling on mountain car (one shared job counter; results identical at any thread count)"))
    print("  others: CPUs other processes kept busy meanwhile; a 2-core machine scales only where it is near 0.")
    print("  cpu efficiency: steps per CPU-second at 2 threads over 1 thread (1.00: threading costs no extra work; the")
    print("  speed-up then follows the free cores, less the tail of trials in flight when the job list runs dry).")
    out["scaling"] = {f"{k}_{n}": med[(k, n)] for (k, n) in med}
    out["scaling_per_cpu_s"] = {f"{k}_{n}": per_cpu[(k, n)] for (k, n) in per_cpu}
    out["speedup_2_threads"] = {k: med[(k, 2)] / med[(k, 1)] for k in ("lanes8", "scalar")}
    out["targets"] = {"lanes": max(mc_ratio[f"lanes{L}"] for L in WIDTHS) >= TARGET_LANES,
                      "lanes_fast": max(mc_ratio[f"fast{L}"] for L in WIDTHS) >= TARGET_FAST}
    out["load_after"] = os.getloadavg()
    return out


if __name__ == "__main__":  # this section alone, with run.py's options
    from run import main

    raise SystemExit(main(["--sections", "lanes", *sys.argv[1:]]))
