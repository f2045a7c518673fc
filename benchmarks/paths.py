"""Section ``paths``: what the default path costs against the scalar kernel, through ``Simulator.run``.

1. One trial (Table 4's mountain-car rule, Eq. 3, partial observability, 1 thread) on the default
   ``evaluation.kernel=lanes`` against ``evaluation.kernel=scalar``: a wave of one job (target >= 0.9x).
2. A population under a synchronous rule (``rule.update=sync``, ``state_reset=episode``,
   ``policy.output=onehot``): 200 rules U(-1, 1) x 1 trial x 10 episodes, mountain car and acrobot, 1 thread,
   ``lanes`` against ``scalar`` (target on mountain car >= 2x, under the default ``evaluation.math=libm``); then
   the same under ``evaluation.math=portable`` (both kernels byte-identical under it too; information only).

Variants are interleaved; each ratio is the median of per-repetition ratios; "same" says whether both
gave byte-identical returns, steps and final weights.

    .venv/bin/python benchmarks/paths.py [--reps N]
"""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import loads, others, rate, set_threads, table, timed, verdict  # noqa: E402

TARGET_ONE_TRIAL = 0.9
TARGET_SYNC = 2.0


def _pair(run_a, run_b, reps: int, budget: float):
    """Interleaved timings of two ``fn(i) -> (steps, outputs)``; returns medians, ratio a/b, same, others."""
    oa, ob = run_a(0)[1], run_b(0)[1]  # warm-up (compile or cache load) and the identity check
    same = all(x.tobytes() == y.tobytes() for x, y in zip(oa, ob))
    ra, rb = [], []
    for i in range(reps):
        ra.append(timed(lambda j: run_a(1 + i)[0], budget)[0])
        rb.append(timed(lambda j: run_b(1 + i)[0], budget)[0])
    ratio = float(np.median([a["steps_per_s"] / b["steps_per_s"] for a, b in zip(ra, rb)]))
    med = lambda rs: float(np.median([r["steps_per_s"] for r in rs]))  # noqa: E731
    oth = float(np.median([r["other_cpus"] or 0.0 for r in ra + rb]))
    return med(ra), med(rb), ratio, same, oth


def run(args) -> dict:
    import plasticrl
    from plasticrl.jobs.rule import paper_weights
    from plasticrl.engine.simulate import RuleSettings, Simulator

    quick = bool(getattr(args, "quick", False))
    reps = 2 if quick else int(getattr(args, "lanes_reps", 0) or 5)
    budget = 0.05 if quick else 0.3
    set_threads(1)
    out, rows = {"load_before": os.getloadavg()}, []

    task = plasticrl.make_task("mountain_car")
    rule = RuleSettings()
    w = np.asarray(paper_weights("mountain_car", rule))[None, :]
    E = 50 if quick else 500

    def one(kernel):
        sim = Simulator(task, rule, kernel=kernel)
        return lambda i: (lambda r: (int(r.steps.sum()), (r.returns, r.steps, r.final_weights)))(sim.run(w, 1, E, seed=1 + i))

    a, b, ratio, same, oth = _pair(one("lanes"), one("scalar"), reps, budget)
    out["one_trial"] = {"lanes": a, "scalar": b, "ratio": ratio, "same": same, "other_cpus": oth}
    rows.append(["one trial, Table 4's rule", "mountain_car", rate(a), rate(b), f"{ratio:.2f}x", "same" if same else "NO",
                 others(oth), verdict(ratio >= TARGET_ONE_TRIAL)])

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        srule = RuleSettings(update="sync", state_reset="episode", output="onehot")
    n_rules = 50 if quick else 200
    for math in ("libm", "portable"):
        for name in ("mountain_car", "acrobot"):
            tk = plasticrl.make_task(name)
            X = np.random.default_rng(0).uniform(-1.0, 1.0, (n_rules, srule.n_weights))

            def pop(kernel, tk=tk, X=X, math=math):
                sim = Simulator(tk, srule, memo=False, kernel=kernel, math=math)
                return lambda i: (lambda r: (int(r.steps.sum()), (r.returns, r.steps, r.final_weights)))(sim.run(X, 1, 10, seed=1 + i))

            a, b, ratio, same, oth = _pair(pop("lanes"), pop("scalar"), reps, budget)
            key = f"sync_{name}" + ("" if math == "libm" else f"_{math}")
            out[key] = {"lanes": a, "scalar": b, "ratio": ratio, "same": same, "other_cpus": oth, "math": math}
            label = f"sync, {n_rules} rules x 1 trial x 10 ep." + ("" if math == "libm" else f", math={math}")
            target = verdict(ratio >= TARGET_SYNC) if name == "mountain_car" and math == "libm" else ""
            rows.append([label, name, rate(a), rate(b), f"{ratio:.2f}x", "same" if same else "NO", others(oth), target])
    print(table(["workload", "task", "lanes (default) st/s", "scalar st/s", "lanes/scalar", "identical", "others", "target"],
                rows, f"paths: Simulator.run on evaluation.kernel=lanes vs scalar, 1 thread (median of {reps} interleaved)"))
    print(f"  targets: one trial >= {TARGET_ONE_TRIAL}x, sync population on mountain car >= {TARGET_SYNC}x; {loads(out)}")
    return out


if __name__ == "__main__":  # this section alone, with run.py's options
    from run import main

    raise SystemExit(main(["--sections", "paths", *sys.argv[1:]]))
