"""Section ``population``: one generation's fitness evaluation on mountain car (200 rules U(-1, 1) x 1
trial x 10 episodes, Section 3.5) on 1 thread and on 2 threads, interleaved; the median speed-up.
The bound of a static split of 200 jobs over 2 threads is printed beside it."""

from __future__ import annotations

import numpy as np
from harness import others, rate, set_threads, table, timed, verdict

TARGET_SPEEDUP = 1.8


def run(args) -> dict:
    import numba

    import plasticrl
    from plasticrl.engine.simulate import Simulator

    sim = Simulator(plasticrl.make_task("mountain_car"))
    X = np.random.default_rng(0).uniform(-1, 1, (200, sim.rule.n_weights))
    reps = 2 if args.quick else args.pop_reps
    recs = {1: [], 2: []}
    for n in (1, 2):
        set_threads(n)
        sim.run(X, 1, 10, seed=0)  # warm-up at this thread count
    for i in range(reps):
        for n in (1, 2):
            set_threads(n)
            rec, _ = timed(lambda j: sim.run(X, 1, 10, seed=j).steps.sum(), 0.3 if args.quick else 1.0)
            recs[n].append(rec)
    med = {n: float(np.median([r["steps_per_s"] for r in recs[n]])) for n in recs}
    speedup = med[2] / med[1]
    steps = sim.run(X, 1, 10, seed=0).steps.sum(axis=(1, 2))
    per_thread = [int(steps[: len(steps) // 2].sum()), int(steps[len(steps) // 2:].sum())]
    bound = float(steps.sum() / max(per_thread))
    evals = {n: med[n] * X.shape[0] / steps.sum() for n in med}  # rules evaluated per second
    rows = [[f"{n} thread{'s' if n > 1 else ''}", rate(med[n]), others(float(np.median([r["other_cpus"] or 0 for r in recs[n]]))),
             f"{evals[n]:.0f}"] for n in (1, 2)]
    print(table(["threads", "steps/s", "others", "evals/s"], rows, "population: 200 rules x 1 trial x 10 episodes, mountain car"))
    print(f"  2-thread speed-up {speedup:.2f}x (static-split bound {bound:.2f}x, threads available {numba.config.NUMBA_NUM_THREADS}) "
          f"{verdict(speedup >= TARGET_SPEEDUP)} (>= {TARGET_SPEEDUP}x where both cores are free)")
    return {"steps_per_s": med, "speedup": speedup, "static_split_bound": bound, "runs": recs}
