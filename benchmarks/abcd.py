"""Section ``abcd``: the ABCD rule forms (issue 22) against Eq. 3, agent-steps/s per synapse, as ratios.

Workload: 200 rules U(-1, 1) x 1 trial x 10 episodes, partial observability, ``policy.output=winner`` (the
families preset's reading: a shared ABCD rule under tanh ties at every step and would time the tie path), on
mountain car and acrobot, ONE thread, per kernel (``scalar``, ``lanes`` 8 wide). The forms are called in turn
(interleaved, so the machine's load hits all alike); each figure is the median over repetitions of population
agent-steps/s, and "per synapse" multiplies by the policy's synapse count (the same for every form on a task,
so the ratios are those of agent-steps/s). Each ratio is the median of the per-repetition ratios to Eq. 3 under
the same kernel. Different rules give different trajectories (episode lengths, ties); agent-steps/s counts the
steps really simulated. Target (issue 22, information only): every new form >= 0.9x Eq. 3.

    .venv/bin/python benchmarks/abcd.py [--quick] [--reps N] [--json out.json]
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import loads, others, rate, set_threads, table, timed, verdict  # noqa: E402
from lanes import _caller  # noqa: E402  (one population evaluation per call, as the lanes section times it)

TARGET = 0.9
FORMS = {"eq3": dict(form=3), "abcd": dict(form=4, normalise="max_abs"),
         "abcd_mod": dict(form=4, modulation="reward", normalise="max_abs"),
         "abcd_synapse": dict(form=5, modulation="reward", normalise="max_abs")}
TASKS = ("mountain_car", "acrobot")


def run(args) -> dict:
    import plasticrl
    from plasticrl.engine.lanes import lanes_kernel
    from plasticrl.kernels.rule import RuleSettings
    from plasticrl.engine.simulate import Simulator, population_kernel

    quick = bool(getattr(args, "quick", False))
    reps = 2 if quick else int(getattr(args, "lanes_reps", 0) or 5)
    n_rules, E = (50 if quick else 200), 10
    budget = 0.05 if quick else 0.25
    out = {"load_before": os.getloadavg(), "reps": reps, "rules": n_rules, "episodes": E}
    rows = []
    set_threads(1)
    for name in TASKS:
        task = plasticrl.make_task(name)
        fns, n_syn = {}, task.n_synapses
        for form, kw in FORMS.items():
            sim = Simulator(task, RuleSettings(output="winner", **kw))
            X = np.random.default_rng(0).uniform(-1.0, 1.0, (n_rules, sim.n_weights))
            fns[("scalar", form)] = _caller(population_kernel(sim.spec), sim, X, E)
            fns[("lanes", form)] = _caller(lanes_kernel(sim.spec, 8), sim, X, E)
        for fn in fns.values():  # warm-up: compile or load from the cache
            fn(0)
        recs = {k: [] for k in fns}
        for i in range(reps):
            for k, fn in fns.items():
                rec, _ = timed(lambda j: fn(1 + i), budget)
                recs[k].append(rec)
        res = {}
        for (kern, form), v in recs.items():
            sps = float(np.median([r["steps_per_s"] for r in v]))
            ratio = float(np.median([r["steps_per_s"] / s["steps_per_s"] for r, s in zip(v, recs[(kern, "eq3")])]))
            oth = float(np.median([r["other_cpus"] or 0.0 for r in v]))
            res[f"{kern}_{form}"] = {"steps_per_s": sps, "synapse_steps_per_s": sps * n_syn, "ratio_to_eq3": ratio,
                                     "other_cpus": oth}
            rows.append([name, kern, form, rate(sps), rate(sps * n_syn), f"{ratio:.2f}x", others(oth),
                         verdict(None if form == "eq3" else ratio >= TARGET)])
        out[name] = {"n_synapses": n_syn, **res}
    print(table(["task", "kernel", "rule", "agent-steps/s", "x synapses", "vs eq3", "others", "target"], rows,
                f"abcd: {n_rules} rules U(-1,1) x 1 trial x {E} episodes, partial observability, policy.output=winner, "
                f"1 thread (median of {reps} interleaved repetitions)"))
    print(f"  target: every ABCD form >= {TARGET}x Eq. 3's agent-steps/s per synapse; {loads(out)}")
    return out


if __name__ == "__main__":  # this section alone, with run.py's options
    from run import main

    raise SystemExit(main(["--sections", "abcd", *sys.argv[1:]]))
