"""A/B of the population kernels, for comparing commits (docs/results/bench/inline.md): agent-steps/s of the
scalar, lanes and lanes_fast kernels on 64 rules near Table 4's (seeded), 1 trial x 10 episodes, one thread, 5
interleaved repetitions (medians). Usage as ``benchmarks/ab_minimal.py``; an optional task name (default
mountain_car). A timing, not a test.
"""

import sys
import time

import numba
import numpy as np

import plasticrl
from plasticrl.analysis.paper import TABLE4
from plasticrl.engine.simulate import RuleSettings, Simulator


def main(name: str = "mountain_car") -> None:
    numba.set_num_threads(1)
    task = plasticrl.make_task(name)
    w = np.array(TABLE4[name], dtype=float)
    W = w + 0.05 * np.random.default_rng(0).standard_normal((64, w.size))
    sims = {k: Simulator(task, RuleSettings(), memo=False, kernel=k) for k in ("scalar", "lanes", "lanes_fast")}
    for s in sims.values():
        s.run(W[:8], 1, 2, seed=1)  # compiles

    def rate(s):
        t = time.perf_counter()
        n = s.run(W, 1, 10, seed=1).steps.sum()
        return n / (time.perf_counter() - t)

    res = {k: [] for k in sims}
    for _ in range(5):
        for k, s in sims.items():
            res[k].append(rate(s))
    sc = np.median(res["scalar"])
    print(name, " ".join(f"{k} {np.median(v) / 1e6:.2f}M ({np.median(v) / sc:.2f}x)" for k, v in res.items()))


if __name__ == "__main__":
    main(*sys.argv[1:2])
