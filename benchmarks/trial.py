"""Section ``trial``: one RL trial (env + policy + Eq. 3 rule, partial observability) on ONE thread.

Per task: the engine's kernel against the plain-Python ``plasticrl.oracle.reference.reference_trial`` (same
rule, same stream; "same" says whether both produced the same episodes). On mountain car also against
``benchmarks/minimal.py``, a minimal numba loop of the same work (the serial chain's limit; the scalar kernel
under the loop's own synapse order, ``policy.order=output``, and the same returns), timed in the same run:
target kernel >= 0.9x of it.
"""

from __future__ import annotations

import math

import numpy as np
from harness import TASKS, long_lived_rule, others, rate, set_threads, table, timed, verdict

TARGET_OF_MINIMAL = 0.9  # mountain car: kernel / minimal loop
TARGET_OF_REFERENCE = 100.0  # kernel / plain Python, every task


def run(args) -> dict:
    from minimal import minimal_mountain_car

    import plasticrl
    from plasticrl.oracle.reference import reference_trial
    from plasticrl.kernels.rng import stream_seed
    from plasticrl.engine.simulate import RuleSettings, Simulator

    set_threads(1)
    budget, ref_budget = (0.3, 0.3) if args.quick else (args.numba_time, args.ref_time)
    out, rows = {}, []
    for name in TASKS:
        task = plasticrl.make_task(name)
        sim = Simulator(task)
        w, length = long_lived_rule(sim, 50 if args.quick else 1000)
        E = 10 if args.quick else max(10, int(math.ceil(1e5 / max(length, 1.0))))
        sim.run(w, 1, 2, seed=1)  # warm-up
        k, _ = timed(lambda i: sim.run(w, 1, E, seed=1 + i).steps.sum(), budget, min_calls=3)
        first = sim.run(w, 1, E, seed=1)
        E_ref = max(1, min(E, int(ref_budget * 2e4 / max(length, 1.0))))
        got = []

        def ref(i):
            r, s, _ = reference_trial(task, sim.rule, w, E_ref, seed=1, individual=0, trial=0)
            got.append((r, s))
            return s.sum()

        r, _ = timed(ref, ref_budget)
        same = bool(np.array_equal(got[0][1], first.steps[0, 0, :E_ref]) and np.array_equal(got[0][0], first.returns[0, 0, :E_ref]))
        rec = {"mean_episode_steps": length, "episodes": E, "kernel": k, "reference": r, "reference_same": same,
               "kernel_over_reference": k["steps_per_s"] / r["steps_per_s"]}
        row = [name, f"{length:.0f}", rate(k["steps_per_s"]), others(k["other_cpus"]), rate(r["steps_per_s"]),
               f"{rec['kernel_over_reference']:.0f}", "yes" if same else "NO", verdict(rec["kernel_over_reference"] >= TARGET_OF_REFERENCE)]
        if name == "mountain_car":
            # the minimal loop visits the synapses output-major (its own fixed order): the kernel runs the same
            # reading for this comparison (the default, input-major, is timed above)
            mini = Simulator(task, RuleSettings(order_major="output"), kernel="scalar")
            mini.run(w, 1, 2, seed=1)  # warm-up (compiles)
            same_work = mini.run(w, 1, E, seed=1)
            ret, st = np.zeros(E), np.zeros(E, dtype=np.int64)
            seed = stream_seed(np.uint64(1), 0, 0)
            minimal_mountain_car(w, 2, seed, ret, st)  # warm-up
            pairs = []
            for i in range(3 if args.quick else 7):  # interleaved, so that load hits both alike
                kk, _ = timed(lambda j: mini.run(w, 1, E, seed=1).steps.sum(), budget / 7)
                mm, _ = timed(lambda j: (minimal_mountain_car(w, E, seed, ret, st), st.sum())[1], budget / 7)
                pairs.append((kk["steps_per_s"], mm["steps_per_s"]))
            same_min = bool(np.array_equal(ret, same_work.returns[0, 0]) and np.array_equal(st, same_work.steps[0, 0]))
            ratio = float(np.median([a / b for a, b in pairs]))
            rec["minimal"] = {"steps_per_s": float(np.median([b for _, b in pairs])), "same_returns": same_min,
                              "kernel_over_minimal": ratio, "pairs": pairs}
            row += [rate(rec["minimal"]["steps_per_s"]), f"{ratio:.2f}x", verdict(ratio >= TARGET_OF_MINIMAL and same_min)]
        else:
            row += ["", "", ""]
        out[name] = rec
        rows.append(row)
    print(table(["task", "steps/ep", "kernel st/s", "others", "python st/s", "ratio", "same", ">=100x",
                 "minimal st/s", "kernel/min", ">=0.9x"], rows,
                "trial: one RL trial, Eq. 3, partial observability, 1 thread"))
    print("  minimal: benchmarks/minimal.py, the same mountain-car work as one plain loop (median of interleaved pairs);")
    print("  others: CPUs other processes used during the kernel timing (a 2-core machine is only fair near 0).")
    return out
