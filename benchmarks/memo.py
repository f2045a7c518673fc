"""Section ``memo``: branch memoisation (``evaluation.memo``), work and wall time with it on and off.

1. A testing phase (30 trials; 1000 episodes, ``--quick``: 100) of one rule: acrobot (Table 4's rule) and
   cart pole (``benchmarks/rules/cart_pole_onehot3.json``, a rule that balances for long under
   ``policy.output=onehot task.physics.n_actions=3 rule.state_reset=episode``, evolved by the command in
   that file; episodes capped at 20,000 steps here). Simulated steps are counted from the trials the
   kernel ran. Targets: >= 8x fewer simulated steps on acrobot, >= 12x on cart pole.
2. Section 3.5's fitness evaluation at the paper's 5 trials: one generation of cart pole (population 80)
   and of the NS mountain car (population 100), U(-1, 1) rules. Target: >= 1.6x faster.
Both settings give identical numbers (checked here too).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from harness import rate, table, verdict

RULE = Path(__file__).with_name("rules") / "cart_pole_onehot3.json"


def _steps_simulated(sim, W, T, E, seed):
    """(rollout, steps the kernel ran, wall) of one run: with memo, only the simulated trials count."""
    from plasticrl.engine.branches import memo_plan

    t0 = time.perf_counter()
    if sim.memo:
        jobs, source, _, _ = memo_plan(sim.run_jobs, sim.max_ties, W, T, E, seed, 0, 0)
        wall = time.perf_counter() - t0
        return jobs.returns[source.reshape(-1)], int(jobs.steps.sum()), wall
    ro = sim.run(W, T, E, seed)
    return ro.returns.reshape(-1, E), int(ro.steps.sum()), time.perf_counter() - t0


def run(args) -> dict:
    import plasticrl
    from plasticrl.analysis.paper import TABLE4
    from plasticrl.kernels.rule import RuleSettings
    from plasticrl.engine.simulate import Simulator

    E = 100 if args.quick else 1000
    cp_rule = json.loads(RULE.read_text())
    cases = {
        "acrobot": (plasticrl.make_task("acrobot"), RuleSettings(), np.array(TABLE4["acrobot"])),
        "cart_pole": (plasticrl.make_task("cart_pole", max_steps=20000, physics__n_actions=3),
                      RuleSettings(output="onehot", state_reset="episode"), np.array(cp_rule["weights"])),
    }
    out, rows = {}, []
    for name, (task, rule, w) in cases.items():
        rec = {}
        for memo in (True, False):
            sim = Simulator(task, rule, memo=memo)
            sim.run(w, 2, 2, seed=0)  # warm-up
            R, n_steps, wall = _steps_simulated(sim, w[None, :], 30, E, seed=0)
            rec[memo] = (R, n_steps, wall)
        same = rec[True][0].tobytes() == rec[False][0].tobytes()
        fewer = rec[False][1] / rec[True][1]
        target = 8.0 if name == "acrobot" else 12.0
        out[name] = {"episodes": E, "steps_memo": rec[True][1], "steps_all": rec[False][1], "fewer": fewer,
                     "wall_memo_s": rec[True][2], "wall_all_s": rec[False][2], "same": same}
        rows.append([f"test {name} 30x{E}", rate(rec[True][1]), rate(rec[False][1]), f"{fewer:.1f}x",
                     f"{rec[True][2]:.2f}", f"{rec[False][2]:.2f}", f"{rec[False][2] / rec[True][2]:.1f}x",
                     "yes" if same else "NO", verdict(fewer >= target and same) + f" (>= {target:g}x steps)"])
    fit = {"cart_pole": (plasticrl.make_task("cart_pole"), 80), "ns_mountain_car": (plasticrl.make_task("ns_mountain_car"), 100)}
    for name, (task, pop) in fit.items():
        X = np.random.default_rng(0).uniform(-1, 1, (pop, 6))
        episodes = 350 if name == "ns_mountain_car" else 10
        wall, res = {}, {}
        for memo in (True, False):
            sim = Simulator(task, memo=memo)
            sim.run(X[:2], 5, 2, seed=0)
            t0 = time.perf_counter()
            res[memo] = sim.run(X, 5, episodes, seed=1).returns
            wall[memo] = time.perf_counter() - t0
        same = res[True].tobytes() == res[False].tobytes()
        speed = wall[False] / wall[True]
        out[f"fitness_{name}"] = {"wall_memo_s": wall[True], "wall_all_s": wall[False], "speedup": speed, "same": same}
        rows.append([f"fitness {name} {pop}x5x{episodes}", "", "", "", f"{wall[True]:.2f}", f"{wall[False]:.2f}", f"{speed:.1f}x",
                     "yes" if same else "NO", verdict(speed >= 1.6 and same) + " (>= 1.6x)"])
    print(table(["work", "steps (memo)", "steps (all)", "fewer", "memo s", "all s", "faster", "same", "target"], rows,
                "memo: branch memoisation on vs off (evaluation.memo), all threads"))
    return out
