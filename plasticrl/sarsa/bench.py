"""Measurements of the SARSA agent (not tests): Table 2's SARSA columns and the kernels' speed.

``python -m plasticrl.sarsa.bench speed``            agent-steps/s, kernel (1 thread) vs plain Python
``python -m plasticrl.sarsa.bench table2 [TASK ...]`` 30 trials x 1000 episodes, mean of the last 200
``python -m plasticrl.sarsa.bench table1``           Table 1 at the default budget, and the search's
                                                     convergence over grids
"""

import sys
import time

import numba
from omegaconf import OmegaConf

from ..envs import build_task
from ..report.paper import TABLE2
from .agent import run_sarsa
from .config import load_task_config
from .reference import reference_steps_per_second



def _task(name, obs):
    cfg = load_task_config(name)
    return build_task(cfg, obs), dict(OmegaConf.to_container(cfg.sarsa[obs], resolve=True))


def speed(name="mountain_car", obs="full", trials=16, episodes=20, ref_steps=20_000):
    """Agent-steps/s of the kernel on one thread and of the plain-Python reference (same settings,
    the same early phase of learning: the first episodes of a trial)."""
    task, s = _task(name, obs)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        run_sarsa(task, s, 1, 1, 0)  # compile / load
        t0 = time.perf_counter()
        _, steps = run_sarsa(task, s, trials, episodes, 0)
        kernel = steps.sum() / (time.perf_counter() - t0)
    finally:
        numba.set_num_threads(before)
    ref = reference_steps_per_second(task, s, ref_steps)
    return kernel, ref


def table2(name, obs, trials=30, episodes=1000, last=200, seed=0, **over):
    task, s = _task(name, obs)
    s = {**s, **over}
    t0 = time.perf_counter()
    R, S = run_sarsa(task, s, trials, episodes, seed)
    dt = time.perf_counter() - t0
    per_trial = R[:, -last:].mean(axis=1)
    return float(R[:, -last:].mean()), float(per_trial.std()), dt, int(S.sum()), s


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    what = argv[0] if argv else "speed"
    if what == "speed":
        k, r = speed()
        print(f"mountain car full nT=12: kernel {k:,.0f} steps/s (1 thread), plain Python {r:,.0f} steps/s, "
              f"ratio {k / r:.0f}")
    elif what == "table2":
        jobs = [a.split(":") for a in argv[1:]] or [["mountain_car", "full"], ["mountain_car", "partial"],
                                                   ["acrobot", "full"], ["acrobot", "partial"]]
        for job in jobs:
            name, obs = job[0], job[1]
            over = {"traces": job[2]} if len(job) > 2 else {}
            m, sd, dt, n, s = table2(name, obs, **over)
            print(f"{name} {obs} {over or ''}: last-200 mean {m:.1f} (sd over trials {sd:.1f}; paper "
                  f"{TABLE2.get(name, {}).get('sarsa_' + obs, float('nan'))}) [{dt:.0f} s, {n / dt:,.0f} steps/s, "
                  f"{numba.get_num_threads()} threads]")
    elif what == "table1":
        from .table1 import DOMAINS, LEVELS, exact_optimum_convergence, level_task, table1

        for d in DOMAINS:
            for level, p in LEVELS:
                task, _ = level_task(d, p)
                res = exact_optimum_convergence(task.levels[0], grids=(250, 500, 1000, 2000, 4000, 8000))
                print(d, level, {g: o.ret for g, o in res.items()})
        t0 = time.perf_counter()
        df = table1()
        print(df.to_string())
        print(f"table1: {time.perf_counter() - t0:.0f} s")
    else:
        raise SystemExit(f"unknown measurement {what!r}; use speed | table2 | table1")


if __name__ == "__main__":
    main()
