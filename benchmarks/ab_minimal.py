"""A/B of the scalar kernel against ``benchmarks/minimal.py``, for comparing commits (docs/results/bench/inline.md).

One trial of Table 4's mountain-car rule on the scalar kernel (``memo=False``; the minimal loop's synapse order,
``policy.order=output``, unless another is given), 400 episodes, against the minimal loop on the same rule and
stream: 7 interleaved pairs; prints the medians and the median ratio. Another commit's package::

    git archive <commit> plasticrl | tar -x -C /tmp/ab/<commit>
    PYTHONPATH=/tmp/ab/<commit> NUMBA_CACHE_DIR=/tmp/ab/cache_<commit> .venv/bin/python benchmarks/ab_minimal.py

A timing, not a test: on a shared machine stop the other work first (``make bench``'s ``trial`` section makes the
same comparison inside one run).
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import plasticrl  # noqa: E402
from minimal import minimal_mountain_car  # noqa: E402
from plasticrl.analysis.paper import TABLE4  # noqa: E402
from plasticrl.kernels.rng import stream_seed  # noqa: E402
from plasticrl.engine.simulate import RuleSettings, Simulator  # noqa: E402

EPISODES, PAIRS = 400, 7


def main(order: str = "output") -> None:
    sim = Simulator(plasticrl.make_task("mountain_car"), RuleSettings(order_major=order), memo=False, kernel="scalar")
    w = np.array(TABLE4["mountain_car"], dtype=float)
    ret, st = np.zeros(EPISODES), np.zeros(EPISODES, dtype=np.int64)
    seed = stream_seed(np.uint64(1), 0, 0)
    sim.run(w, 1, 2, seed=1)  # warm-up: compiles
    minimal_mountain_car(w, 2, seed, ret, st)

    def kernel():
        t = time.perf_counter()
        n = sim.run(w, 1, EPISODES, seed=1).steps.sum()
        return n / (time.perf_counter() - t)

    def minimal():
        t = time.perf_counter()
        minimal_mountain_car(w, EPISODES, seed, ret, st)
        return st.sum() / (time.perf_counter() - t)

    pairs = [(kernel(), minimal()) for _ in range(PAIRS)]
    k, m = (np.median([p[i] for p in pairs]) for i in (0, 1))
    print(f"kernel {k / 1e6:.2f} M/s minimal {m / 1e6:.2f} M/s ratio {np.median([a / b for a, b in pairs]):.3f}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
