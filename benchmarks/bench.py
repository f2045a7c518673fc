"""Throughput benchmarks of the plasticrl kernels (``make bench``).

Sections (each prints a table; all figures also go to ``outputs/bench/bench.json``):

1. ``trial``      -- agent-steps/s of the full online loop (env + policy + Eq. 3 rule) of one RL trial,
                     numba kernel on ONE thread vs the plain-Python/numpy :func:`plasticrl.reference.reference_trial`,
                     for mountain_car, acrobot, cart_pole, ns_mountain_car (partial observability).
2. ``population`` -- the population kernel on mountain car (200 random rules U(-1, 1) x 1 trial x 10 episodes:
                     one generation's fitness evaluation, Section 3.5) on 1 thread vs 2 threads, with the load
                     average beside it; fitness evaluations per second at "generation 0".
3. hooks for parts written elsewhere, each skipped with a note when its module is not there:
   ``sarsa``      -- SARSA(lambda) agent-steps/s (mountain car, full state, Table 3's nT = 12) vs a plain-Python
                     SARSA (``plasticrl.sarsa.reference``), see :func:`sarsa_reference_runner`;
   ``evolution``  -- share of a generation's wall time spent outside the population kernel, in the project's
                     own training job (``plasticrl.evolution`` through ``plasticrl.experiment.prepare``), see
                     :func:`evolution_job_runner`.

Targets (from the issue) are printed as PASS/MISS for information only: nothing here asserts on a timing.
Steps/s is always ``sum(steps) / wall time`` of work that was actually run, after a warm-up (compilation)
call. Beside each figure: this process's CPU time over wall time, and how many CPUs *other* processes kept busy
meanwhile (from /proc/stat), so that a timing taken on a loaded machine can be recognised as such.

    .venv/bin/python benchmarks/bench.py            # full run (a few minutes)
    .venv/bin/python benchmarks/bench.py --quick    # smoke version (seconds of timing per section)
    .venv/bin/python benchmarks/bench.py --json out.json --sections trial population
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import platform
import sys
import time
import traceback
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
CONF = str(ROOT / "conf")
TASKS = ("mountain_car", "acrobot", "cart_pole", "ns_mountain_car")
SECTIONS = ("trial", "population", "sarsa", "evolution")

TARGET_MC_STEPS = 5e6  # mountain car, agent-steps/s on one core
TARGET_TRIAL_RATIO = 100.0  # numba / numpy, every task
TARGET_SPEEDUP_2T = 1.7  # population kernel, 2 threads vs 1 (idle machine)
TARGET_SARSA_RATIO = 50.0  # numba / plain-Python SARSA
TARGET_OUTSIDE_SHARE = 0.05  # share of a generation's wall time outside the population kernel
MAX_ABS_WEIGHT = 50.0  # rule choice: policy weights beyond this saturate tanh (see choose_rule)


# ----------------------------------------------------------------------------- helpers


def verdict(ok: bool | None) -> str:
    return "n/a" if ok is None else ("PASS" if ok else "MISS")


def loadavg() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def fmt_rate(x: float | None) -> str:
    if x is None or not np.isfinite(x):
        return "-"
    if x >= 1e6:
        return f"{x / 1e6:.2f} M"
    if x >= 1e3:
        return f"{x / 1e3:.1f} k"
    return f"{x:.0f}"


def table(headers: list[str], rows: list[list], title: str | None = None) -> str:
    cells = [[str(c) for c in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(headers)]
    line = "  ".join(h.rjust(w) if i else h.ljust(w) for i, (h, w) in enumerate(zip(headers, widths)))
    out = [title] if title else []
    out += [line, "-" * len(line)]
    for r in cells:
        out.append("  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths))))
    return "\n".join(out)


class Timer:
    """Wall and process-CPU time of a block."""

    def __enter__(self):
        self.w0, self.c0 = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall = time.perf_counter() - self.w0
        self.cpu = time.process_time() - self.c0
        return False


def _proc_stat():
    """(busy, steal) CPU-seconds of the whole machine so far, from /proc/stat (None where unavailable)."""
    try:
        with open("/proc/stat") as fh:
            f = [int(x) for x in fh.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    tick = os.sysconf("SC_CLK_TCK")
    user, nice, system, idle, iowait, irq, softirq, steal = (f + [0] * 8)[:8]
    return (user + nice + system + irq + softirq) / tick, steal / tick


class MachineLoad:
    """How busy the rest of the machine was during a block: CPU-seconds per second used by *other*
    processes (machine busy time minus this process's CPU time), and hypervisor steal, per second."""

    def __enter__(self):
        self.s0, self.t0 = _proc_stat(), time.perf_counter()
        self.c0 = time.process_time()
        return self

    def __exit__(self, *exc):
        s1, wall = _proc_stat(), time.perf_counter() - self.t0
        own = time.process_time() - self.c0
        if self.s0 is None or s1 is None or wall <= 0:
            self.others = self.steal = None
        else:
            self.others = max(0.0, (s1[0] - self.s0[0] - own) / wall)
            self.steal = (s1[1] - self.s0[1]) / wall
        return False

    def as_dict(self):
        return {"other_processes_cpus": self.others, "steal_cpus": self.steal}

    def text(self):
        if self.others is None:
            return "other processes: unknown"
        return f"other processes used {self.others:.2f} CPUs, steal {self.steal:.2f} CPUs"


def repeat_until(fn, min_time: float, min_calls: int = 1, max_calls: int = 10**6):
    """Call ``fn(i)`` (returns a step count) until ``min_time`` seconds of wall have been spent.

    Returns ``(total_steps, wall, cpu, calls, results)``; ``results`` keeps every return value (with the call's
    wall time) so that nothing the calls computed can be thrown away unseen.
    """
    total, wall, cpu, calls, results = 0, 0.0, 0.0, 0, []
    while calls < max_calls and (wall < min_time or calls < min_calls):
        with Timer() as t:
            res = fn(calls)
        wall += t.wall
        cpu += t.cpu
        total += int(res[0])
        results.append((res, t.wall))
        calls += 1
    return total, wall, cpu, calls, results


def best_call_rate(results) -> float:
    """Steps/s of the fastest call of :func:`repeat_until` (less sensitive to a burst of outside load)."""
    return max(int(res[0]) / w for res, w in results if w > 0)


def compose_cfg(*overrides: str):
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=CONF, version_base=None):
        return compose("config", overrides=list(overrides))


def make_task(name: str, observability: str = "partial"):
    from plasticrl.envs import build_task

    cfg = compose_cfg(f"task={name}")
    return cfg, build_task(cfg.task, observability)


def set_threads(n: int) -> int:
    import numba

    n = max(1, min(int(n), int(numba.config.NUMBA_NUM_THREADS)))
    numba.set_num_threads(n)
    return n


def note(msg: str) -> None:
    print(f"  note: {msg}")


# ----------------------------------------------------------------------------- 1. one trial, numba vs numpy


def choose_rule(sim, paper: np.ndarray | None, n_candidates: int, probe_episodes: int, seed: int = 12345):
    """A rule whose episodes are long, so that the timing is of steps, not of episode resets.

    Table 4's rule when its episodes last at least ``min(500, max_steps / 2)`` steps; otherwise the rule with
    the longest episodes among ``n_candidates`` seeded U(-1, 1) rules whose policy weights stay moderate
    (``|W| <= MAX_ABS_WEIGHT``): a rule that drives the weights to +-1e5 saturates every tanh, and libm's
    tanh is much cheaper there, which would flatter the kernel by ~20%. Returns
    ``(w, source, mean episode length, paper rule's mean episode length)``.
    """
    long_enough = min(500.0, sim.task.max_steps / 2)
    paper_len = None
    if paper is not None:
        ro = sim.run(paper, 1, probe_episodes, seed=0)
        paper_len = float(ro.steps.mean())
        if paper_len >= long_enough and bool(np.isfinite(ro.final_weights).all()):
            return paper.copy(), "paper", paper_len, paper_len
    cands = np.random.default_rng(seed).uniform(-1.0, 1.0, (n_candidates, 6))
    ro = sim.run(cands, 1, probe_episodes, seed=0)
    mean_len = ro.steps[:, 0, :].mean(axis=1)
    big = np.abs(np.nan_to_num(ro.final_weights, nan=np.inf)).max(axis=(1, 2, 3))
    ok = big <= MAX_ABS_WEIGHT
    if not ok.any():
        ok = np.isfinite(big)
    i = int(np.argmax(np.where(ok, mean_len, -1.0)))
    return cands[i].copy(), f"U(-1,1) #{i}", float(mean_len[i]), paper_len


def bench_trial(args) -> dict:
    import numba

    from plasticrl.reference import reference_trial
    from plasticrl.simulate import RuleSettings, Simulator

    rule = RuleSettings()  # Eq. 3, the paper's form
    t_numba = 0.3 if args.quick else args.numba_time
    t_ref = 0.3 if args.quick else args.ref_time
    out = {"rule": "eq3", "observability": "partial", "threads": 1, "tasks": {}}
    rows = []
    set_threads(1)
    for name in TASKS:
        cfg, task = make_task(name)
        sim = Simulator(task, rule)
        paper = cfg.task.get("paper_rule")
        paper = None if paper is None else np.asarray(list(paper), dtype=np.float64)
        with Timer() as tc:  # compiles on the first task (or loads the cache)
            w, source, mean_len, paper_len = choose_rule(sim, paper, 50 if args.quick else 1000, 3)
        # episodes per call: about 10^5 steps a call on the long tasks, at least 10 episodes
        E = max(10, int(math.ceil(1e5 / max(mean_len, 1.0)))) if not args.quick else 10
        sim.run(w, 1, 2, seed=1)  # warm-up of exactly this code path
        # calibrate trials per call so that one call is ~ a tenth of the budget
        with Timer() as t1:
            ro = sim.run(w, 1, E, seed=1)
        per_trial = max(t1.wall, 1e-6)
        T = max(1, int(t_numba / 10 / per_trial))
        with MachineLoad() as ml_k:
            res = repeat_until(lambda i: (int(sim.run(w, T, E, seed=1 + i).steps.sum()),), t_numba, min_calls=3)
        n_steps, wall, cpu, calls, k_calls = res
        k_rate = n_steps / wall
        k_best = best_call_rate(k_calls)
        # the reference: same rule, same stream as the kernel's trial 0 (individual 0, trial 0, seed 1)
        ref_kernel = sim.run(w, 1, E, seed=1)
        r_ref, s_ref, _ = reference_trial(task, rule, w, 1, seed=1, individual=0, trial=0)  # warm (imports, caches)
        with Timer() as tr1:
            r_ref, s_ref, _ = reference_trial(task, rule, w, 2, seed=1, individual=0, trial=0)
        ref_rate0 = s_ref.sum() / max(tr1.wall, 1e-9)
        E_ref = max(1, min(E, int(math.ceil(t_ref / 3 * ref_rate0 / max(mean_len, 1.0)))))
        ref_out = []

        def ref_call(i):
            r, s, Wr = reference_trial(task, rule, w, E_ref, seed=1, individual=0, trial=i)
            ref_out.append((r, s, Wr))
            return (int(s.sum()),)

        with MachineLoad() as ml_r:
            r_steps, r_wall, r_cpu, r_calls, _ = repeat_until(ref_call, t_ref, min_calls=1)
        r_rate = r_steps / r_wall
        # sanity: the reference's trial 0 did the same work as the kernel's trial 0
        r0, s0, _ = ref_out[0]
        ks, kr = ref_kernel.steps[0, 0, :E_ref], ref_kernel.returns[0, 0, :E_ref]
        differ = np.flatnonzero((ks != s0) | (kr != r0))
        agree = int(differ[0]) if differ.size else E_ref  # episodes, from the first, with equal steps and returns
        same = agree == E_ref
        ratio = k_rate / r_rate
        rec = {
            "rule_source": source, "rule": [round(float(x), 6) for x in w],
            "mean_episode_steps": mean_len, "paper_rule_mean_episode_steps": paper_len,
            "numba": {"steps": n_steps, "wall_s": wall, "cpu_s": cpu, "calls": calls, "trials_per_call": T,
                      "episodes_per_trial": E, "steps_per_s": k_rate, "best_call_steps_per_s": k_best,
                      "first_call_s": tc.wall, **ml_k.as_dict()},
            "reference": {"steps": r_steps, "wall_s": r_wall, "cpu_s": r_cpu, "calls": r_calls,
                          "episodes_per_trial": E_ref, "steps_per_s": r_rate, **ml_r.as_dict()},
            "ratio": ratio, "reference_matches_kernel": same, "episodes_agreeing": agree,
            "targets": {"ratio>=100": ratio >= TARGET_TRIAL_RATIO},
        }
        if name == "mountain_car":
            rec["targets"]["steps_per_s>=5M"] = k_rate >= TARGET_MC_STEPS
        out["tasks"][name] = rec
        rows.append([
            name, source, f"{mean_len:.0f}", fmt_rate(k_rate), fmt_rate(k_best), f"{cpu / wall:.2f}", _cpus(ml_k.others), f"{wall:.1f}",
            fmt_rate(r_rate), f"{r_wall:.1f}", f"{ratio:.0f}", f"{agree}/{E_ref}",
            verdict(ratio >= TARGET_TRIAL_RATIO),
            verdict(k_rate >= TARGET_MC_STEPS) if name == "mountain_car" else "",
        ])
        print(f"  {name}: numba {fmt_rate(k_rate)} steps/s, reference {fmt_rate(r_rate)} steps/s", flush=True)
    out["load_after"] = loadavg()
    print()
    print(table(
        ["task", "rule", "steps/ep", "numba st/s", "best call", "cpu/wall", "others", "numba s", "numpy st/s", "numpy s", "ratio",
         "same eps", "ratio>=100", ">=5M st/s"],
        rows, title="1. One RL trial (Eq. 3, partial obs.), numba on 1 thread vs plain numpy reference_trial"))
    print("  steps/ep: mean episode length of the timed rule; numba st/s: over all timed calls (best call: the")
    print("  fastest one; the >=5M verdict uses the former); cpu/wall: this process's CPU time over wall time;")
    print("  others: CPUs kept busy by other processes during the numba timing; same eps: how many of the")
    print("  reference's episodes, from the first, have exactly the kernel's step count and return (same rule and")
    print("  stream). The two sum in different orders, so a long chaotic trajectory can drift apart by rounding.")
    print(f"  threading layer: {_threading_layer()}; numba threads: {numba.get_num_threads()}")
    return out


def _cpus(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def _threading_layer() -> str:
    import numba

    try:
        return numba.threading_layer()
    except ValueError:
        return "not initialised"


# ----------------------------------------------------------------------------- 2. population kernel


def bench_population(args) -> dict:
    import numba

    from plasticrl.simulate import RuleSettings, Simulator

    P, E = 200, 10
    reps = 2 if args.quick else args.pop_reps
    _, task = make_task("mountain_car")
    sim = Simulator(task, RuleSettings())
    W = np.random.default_rng(2024).uniform(-1.0, 1.0, (P, 6))  # "generation 0": random rules
    max_threads = int(numba.config.NUMBA_NUM_THREADS)
    counts = [1, 2] if max_threads >= 2 else [1]
    for n in counts:  # warm up both thread counts
        set_threads(n)
        sim.run(W[:4], 1, 2, seed=0)
    times = {n: [] for n in counts}
    loads = []
    steps_total, same_work = None, True
    others = {n: [] for n in counts}
    for rep in range(reps):  # interleave 1 and 2 threads so that load drift hits both alike
        for n in counts:
            set_threads(n)
            with MachineLoad() as ml, Timer() as t:
                ro = sim.run(W, 1, E, seed=7)
            times[n].append((t.wall, t.cpu))
            others[n].append(ml.others)
            s = int(ro.steps.sum())
            same_work = same_work and steps_total in (None, s)  # thread-independent results: same work each time
            steps_total = s
        loads.append(loadavg())
    set_threads(max_threads)
    job_steps = ro.steps[:, 0, :].sum(axis=1)
    # numba's prange splits the 200 jobs statically into contiguous blocks, one per thread: the best
    # 2-thread speed-up the split allows is total / max(block)
    bound = None
    if 2 in counts:
        blocks = np.array_split(job_steps, 2)
        bound = float(job_steps.sum() / max(b.sum() for b in blocks))
    med = {n: float(np.median([w for w, _ in times[n]])) for n in counts}
    best = {n: float(min(w for w, _ in times[n])) for n in counts}
    cpu = {n: float(np.median([c for _, c in times[n]])) for n in counts}
    speedup = med[1] / med[2] if 2 in counts else None
    speedup_best = best[1] / best[2] if 2 in counts else None
    # repetitions in which other processes left both cores alone (under 0.25 CPU) for both thread counts
    quiet = []
    if 2 in counts:
        quiet = [times[1][r][0] / times[2][r][0] for r in range(reps)
                 if None not in (others[1][r], others[2][r]) and max(others[1][r], others[2][r]) < 0.25]
    speedup_quiet = float(np.median(quiet)) if quiet else None
    out = {
        "task": "mountain_car", "population": P, "trials": 1, "episodes": E, "rules": "U(-1,1), seed 2024",
        "steps_per_generation": steps_total, "same_steps_every_run": same_work, "repetitions": reps, "max_threads": max_threads,
        "threading_layer": _threading_layer(),
        "wall_s": {str(n): [w for w, _ in times[n]] for n in counts},
        "cpu_s": {str(n): [c for _, c in times[n]] for n in counts},
        "median_wall_s": {str(n): med[n] for n in counts}, "best_wall_s": {str(n): best[n] for n in counts},
        "speedup_2_vs_1_median": speedup, "speedup_2_vs_1_best": speedup_best,
        "speedup_2_vs_1_quiet_repetitions": quiet, "speedup_2_vs_1_quiet_median": speedup_quiet,
        "static_split_speedup_bound": bound,
        "fitness_evals_per_s": {str(n): P / med[n] for n in counts},
        "steps_per_s": {str(n): steps_total / med[n] for n in counts},
        "loadavg_during": loads, "other_processes_cpus": {str(n): others[n] for n in counts},
        "targets": {"speedup>=1.7": (speedup >= TARGET_SPEEDUP_2T) if speedup is not None else None},
    }
    oth = {n: (float(np.median(others[n])) if None not in others[n] else None) for n in counts}
    rows = [[f"{n}", f"{med[n]:.3f}", f"{best[n]:.3f}", f"{cpu[n] / med[n]:.2f}", _cpus(oth[n]),
             fmt_rate(steps_total / med[n]), f"{P / med[n]:.0f}"] for n in counts]
    print(table(["threads", "median s", "best s", "cpu/wall", "others", "steps/s", "fitness evals/s"], rows,
                title=f"2. Population kernel: mountain car, {P} random rules x 1 trial x {E} episodes "
                      f"({steps_total:,} steps, median of {reps})"))
    if speedup is not None:
        print(f"  speed-up 2 vs 1 thread: {speedup:.2f}x median, {speedup_best:.2f}x best  "
              f"[target >= {TARGET_SPEEDUP_2T}: {verdict(speedup >= TARGET_SPEEDUP_2T)}]; "
              f"static-split bound for these rules: {bound:.2f}x")
        if quiet:
            print(f"  in the {len(quiet)} of {reps} repetitions with both cores free of other work: {speedup_quiet:.2f}x "
                  f"[{verdict(speedup_quiet >= TARGET_SPEEDUP_2T)}]")
        else:
            note("no repetition had both cores free of other work: the 2-thread figure measures a shared machine")
    else:
        note(f"only {max_threads} numba thread available: no 2-thread figure")
    print(f"  load average (1, 5, 15 min) after each repetition: {loads}")
    print("  others: median CPUs kept busy by other processes during the run (the machine has "
          f"{os.cpu_count()}); a 2-thread speed-up needs both cores free")
    print(f"  fitness evaluations/s at generation 0 (pop {P}, {numba.config.NUMBA_NUM_THREADS} threads): "
          f"{P / med[counts[-1]]:.0f}")
    return out


# ----------------------------------------------------------------------------- 3a. SARSA hook


def sarsa_reference_runner():
    """HOOK (SARSA): ``(f, description)`` with ``f(task, settings, n_episodes, seed) -> (returns, steps)`` a
    plain-Python SARSA(lambda) trial on the kernel's stream of trial 0 (``stream_seed(seed, 0, 0)``), or
    ``(None, why)``. Uses ``plasticrl.sarsa.reference.reference_run_trial``; adapt here if that API changes.
    """
    try:
        mod = importlib.import_module("plasticrl.sarsa.reference")
    except ImportError as err:
        return None, f"plasticrl.sarsa.reference not importable ({err})"
    for name in ("reference_run_trial", "reference_trial"):
        f = getattr(mod, name, None)
        if callable(f):
            return (lambda task, settings, n_episodes, seed: f(task, settings, n_episodes, seed)), f"plasticrl.sarsa.reference.{name}"
    public = [n for n in dir(mod) if not n.startswith("_")]
    return None, f"plasticrl.sarsa.reference has no reference_run_trial (exports: {public}); adapt sarsa_reference_runner()"


def bench_sarsa(args) -> dict:
    try:
        from plasticrl.sarsa import run_sarsa
    except ImportError as err:
        note(f"SARSA skipped: plasticrl.sarsa.run_sarsa not importable ({err})")
        return {"skipped": f"plasticrl.sarsa.run_sarsa not importable ({err})"}
    cfg, task = make_task("mountain_car", "full")
    settings = dict(cfg.task.sarsa.full)
    t_numba = 0.3 if args.quick else args.numba_time
    t_ref = 0.3 if args.quick else args.ref_time
    E = 20 if args.quick else 100
    set_threads(1)
    with Timer() as tc:
        run_sarsa(task, settings, 1, 2, 0)  # compile / load the cache

    def kernel_rate(n_trials, n_episodes):
        def call(i):
            R, S = run_sarsa(task, settings, n_trials, n_episodes, seed=1 + i)
            return (int(S.sum()), float(R.sum()))

        with MachineLoad() as ml:
            res = repeat_until(call, t_numba, min_calls=3)
        return res, ml

    (n_steps, wall, cpu, calls, _), ml_k = kernel_rate(1, E)
    k_rate = n_steps / wall
    out = {"task": "mountain_car", "observability": "full", "settings": settings, "threads": 1,
           "numba": {"steps": n_steps, "wall_s": wall, "cpu_s": cpu, "calls": calls, "episodes_per_trial": E,
                     "steps_per_s": k_rate, "first_call_s": tc.wall, **ml_k.as_dict()}}
    rows = [["numba run_sarsa", f"{E}", fmt_rate(k_rate), f"{cpu / wall:.2f}", _cpus(ml_k.others), f"{wall:.1f}", "", "", ""]]
    ref, how = sarsa_reference_runner()
    if ref is None:
        note(f"SARSA reference skipped: {how}")
        out["reference"] = {"skipped": how}
    else:
        try:
            ref(task, settings, 1, 1)  # warm (imports, the engine's jitted env functions)
            with Timer() as t1:
                _, s1 = ref(task, settings, 1, 1)
            est = sum(s1) / max(t1.wall, 1e-9)
            # the first episodes are the long ones: take as many as fill a third of the budget
            kern = run_sarsa(task, settings, 1, E, seed=1)
            cum = np.cumsum(kern[1][0])
            E_ref = int(max(1, min(E, np.searchsorted(cum, t_ref / 3 * est) + 1)))
            outs = []

            def rcall(i):
                r, st = ref(task, settings, E_ref, 1 + i)
                outs.append((r, st))
                return (int(sum(st)),)

            with MachineLoad() as ml_r:
                r_steps, r_wall, r_cpu, r_calls, _ = repeat_until(rcall, t_ref, min_calls=1)
            r_rate = r_steps / r_wall
            same = bool(np.array_equal(np.asarray(outs[0][1]), kern[1][0, :E_ref])
                        and np.array_equal(np.asarray(outs[0][0]), kern[0][0, :E_ref]))
            # the kernel on exactly the reference's work (the first E_ref episodes of a trial), so that the
            # ratio compares like with like (early episodes are long, with full trace lists)
            T = 1
            (k2_steps, k2_wall, k2_cpu, k2_calls, _), ml_k2 = kernel_rate(T, E_ref)
            k2_rate = k2_steps / k2_wall
            ratio = k2_rate / r_rate
            out["numba_same_work"] = {"steps": k2_steps, "wall_s": k2_wall, "cpu_s": k2_cpu, "calls": k2_calls,
                                      "episodes_per_trial": E_ref, "steps_per_s": k2_rate, **ml_k2.as_dict()}
            out["reference"] = {"function": how, "steps": r_steps, "wall_s": r_wall, "cpu_s": r_cpu, "calls": r_calls,
                                "episodes_per_trial": E_ref, "steps_per_s": r_rate, "matches_kernel": same,
                                **ml_r.as_dict()}
            out["ratio"] = ratio
            out["targets"] = {"ratio>=50": ratio >= TARGET_SARSA_RATIO}
            rows.append(["numba run_sarsa", f"{E_ref}", fmt_rate(k2_rate), f"{k2_cpu / k2_wall:.2f}", _cpus(ml_k2.others),
                         f"{k2_wall:.1f}", "", "", ""])
            rows.append(["plain-Python reference", f"{E_ref}", fmt_rate(r_rate), f"{r_cpu / r_wall:.2f}", _cpus(ml_r.others),
                         f"{r_wall:.1f}", f"{ratio:.0f}", "yes" if same else "NO", verdict(ratio >= TARGET_SARSA_RATIO)])
        except Exception as err:  # an API that differs from the hook's expectation: say so, don't guess
            msg = f"{how} failed: {type(err).__name__}: {err}"
            note(f"SARSA reference skipped: {msg}")
            out["reference"] = {"skipped": msg}
    print(table(["agent", "episodes", "steps/s", "cpu/wall", "others", "wall s", "ratio", "same steps", "ratio>=50"], rows,
                title=f"3a. SARSA(lambda), mountain car full state, Table 3 (nT={settings['tilings']}, "
                      f"alpha={settings['alpha']}, lambda={settings['lambda_']}), 1 thread"))
    print("  ratio: numba over the reference on the same episodes (the first episodes of a trial).")
    return out


# ----------------------------------------------------------------------------- 3b. evolution hook


def evolution_job_runner():
    """HOOK (evolution): ``(run, description)`` with ``run(n_generations, out_dir) -> lines`` running the
    project's own training job (``agent=evolve``, mountain car, one evolutionary trial, a one-episode test
    phase) through :func:`plasticrl.experiment.prepare`, or ``(None, why)``. Adapt here if that API changes.
    """
    try:
        importlib.import_module("plasticrl.evolution")
        from plasticrl.experiment import prepare
    except ImportError as err:
        return None, f"plasticrl.evolution not importable ({err})"

    def run(n_generations: int, out_dir: Path) -> list[str]:
        cfg = compose_cfg("task=mountain_car", "agent=evolve", "evolution.trials=1", f"evolution.generations={n_generations}",
                          "evaluation.trials=1", "evaluation.episodes=1", "evaluation.last=1", "evaluation.progress=false")
        return prepare(cfg).run(Path(out_dir))

    return run, "plasticrl.experiment.prepare(agent=evolve).run"


class KernelClock:
    """Wraps ``plasticrl.simulate.run_population`` to record the wall-clock interval of every call."""

    def __init__(self):
        import plasticrl.simulate as simulate

        self.mod, self.orig, self.calls = simulate, simulate.run_population, []  # (start, end, n_rules)

    @property
    def seconds(self) -> float:
        return float(sum(b - a for a, b, _ in self.calls))

    def __enter__(self):
        orig = self.orig

        def timed(*a, **k):
            t0 = time.perf_counter()
            try:
                return orig(*a, **k)
            finally:
                n = int(a[8].shape[0]) if len(a) > 8 and hasattr(a[8], "shape") else -1  # W_rules
                self.calls.append((t0, time.perf_counter(), n))

        self.mod.run_population = timed
        return self

    def __exit__(self, *exc):
        self.mod.run_population = self.orig
        return False


def bench_evolution(args) -> dict:
    import tempfile

    import numba

    set_threads(int(numba.config.NUMBA_NUM_THREADS))
    n_gen = 4 if args.quick else 15
    pop = int(compose_cfg("task=mountain_car").task.evolution.population)
    out = {"task": "mountain_car", "threads": numba.get_num_threads(), "generations": n_gen, "population": pop}
    run, how = evolution_job_runner()
    if run is None:
        note(f"evolution skipped: {how}")
        out["skipped"] = how
        return out
    try:
        with tempfile.TemporaryDirectory(prefix="plasticrl-bench-") as tmp:
            run(1, Path(tmp) / "warm")  # compile, import pandas/pyarrow, first writes
            with MachineLoad() as ml, KernelClock() as kc, Timer() as t:
                lines = run(n_gen, Path(tmp) / "timed")
    except Exception as err:
        msg = f"{how} failed: {type(err).__name__}: {err}"
        traceback.print_exc()
        note(f"evolution skipped: {msg}")
        out["skipped"] = msg
        return out
    # the population's fitness calls, one a generation (CoSyNe); a generation's cycle runs from the start of
    # one fitness call to the start of the next, and its time outside the kernel is the gap between them
    # (the optimiser's tell/ask, the fitness glue, the table row and the checkpoint written every generation)
    fit = [(a, b) for a, b, n in kc.calls if n == pop]
    periods = [fit[i + 1][0] - fit[i][0] for i in range(len(fit) - 1)]
    gaps = [fit[i + 1][0] - fit[i][1] for i in range(len(fit) - 1)]
    share = float(sum(gaps) / sum(periods)) if periods else None
    whole = 1 - kc.seconds / t.wall
    out.update({"function": how, "job_wall_s": t.wall, "job_kernel_s": kc.seconds, "kernel_calls": len(kc.calls),
                "fitness_calls": len(fit), "generation_period_s": periods, "generation_outside_s": gaps,
                "per_generation_outside_share": share, "whole_job_outside_share": whole, "job_lines": lines,
                **ml.as_dict(),
                "targets": {"outside_share<5%": (share < TARGET_OUTSIDE_SHARE) if share is not None else None}})
    rows = []
    if periods:
        rows.append([f"per generation (median of {len(periods)})", f"{np.median(periods):.3f}",
                     f"{np.median(periods) - np.median(gaps):.3f}", f"{1e3 * np.median(gaps):.1f}",
                     f"{100 * share:.2f} %", verdict(share < TARGET_OUTSIDE_SHARE)])
    rows.append([f"whole job ({n_gen} generations + 1-episode test)", f"{t.wall:.2f}", f"{kc.seconds:.2f}",
                 f"{1e3 * (t.wall - kc.seconds):.0f}", f"{100 * whole:.1f} %", ""])
    print(table(["evolution job (CoSyNe, 1 trial x 10 episodes)", "wall s", "kernel s", "outside ms", "outside share", "<5%"],
                rows, title=f"3b. Evolution on mountain car, pop {pop}: wall time outside run_population "
                            f"({numba.get_num_threads()} threads; {ml.text()})"))
    print("  per generation: from one fitness call of the population kernel to the next (optimiser, glue, checkpoint);")
    print("  whole job: adds the job's one-time costs (set-up, parquet/JSON writes, the test phase).")
    for line in lines:
        if "outside the population kernel" in line:
            print(f"  the job's own figure: {line}")
    return out


# ----------------------------------------------------------------------------- main


def wait_idle(limit: float, threshold: float = 0.5, window: float = 5.0) -> float | None:
    """Sample other processes' CPU use over ``window`` seconds until it is under ``threshold`` or ``limit``
    seconds have passed; returns the last sample."""
    t0 = time.perf_counter()
    while True:
        with MachineLoad() as ml:
            time.sleep(window)
        waited = time.perf_counter() - t0
        if ml.others is None or ml.others < threshold or waited >= limit:
            print(f"waited {waited:.0f} s for an idle machine: other processes use {_cpus(ml.others)} CPUs now")
            return ml.others


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smoke version: short timings, small calibration")
    ap.add_argument("--json", default=str(ROOT / "outputs" / "bench" / "bench.json"), help="where to write the figures")
    ap.add_argument("--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    ap.add_argument("--numba-time", type=float, default=1.5, help="seconds of numba timing per measurement (>= 1)")
    ap.add_argument("--ref-time", type=float, default=3.0, help="seconds of reference timing per measurement")
    ap.add_argument("--pop-reps", type=int, default=5, help="repetitions of the population run per thread count")
    ap.add_argument("--wait-idle", type=float, default=0.0, metavar="SECONDS",
                    help="first wait up to SECONDS for other processes to use under 0.5 CPU (default: don't wait)")
    args = ap.parse_args(argv)
    if args.wait_idle > 0:
        wait_idle(args.wait_idle)

    import numba

    report = {
        "started": time.strftime("%Y-%m-%d %H:%M:%S"), "quick": bool(args.quick),
        "machine": {"python": sys.version.split()[0], "numpy": np.__version__, "numba": numba.__version__,
                    "platform": platform.platform(), "processor": platform.processor(), "cpu_count": os.cpu_count(),
                    "numba_max_threads": int(numba.config.NUMBA_NUM_THREADS)},
        "loadavg_start": loadavg(), "sections": {},
    }
    print(f"plasticrl benchmarks{' (--quick)' if args.quick else ''}: numba {numba.__version__}, numpy {np.__version__}, "
          f"{os.cpu_count()} CPUs, numba max threads {numba.config.NUMBA_NUM_THREADS}; load average {loadavg()}")
    funcs = {"trial": bench_trial, "population": bench_population, "sarsa": bench_sarsa, "evolution": bench_evolution}
    t0 = time.perf_counter()
    for name in SECTIONS:
        if name not in args.sections:
            continue
        print(f"\n== {name} (load average {loadavg()})", flush=True)
        la0 = loadavg()
        try:
            rec = funcs[name](args)
        except Exception as err:  # one broken section must not hide the others
            traceback.print_exc()
            rec = {"error": f"{type(err).__name__}: {err}"}
            note(f"section {name} failed: {type(err).__name__}: {err}")
        rec["loadavg_before"], rec["loadavg_after"] = la0, loadavg()
        report["sections"][name] = rec
    report["loadavg_end"] = loadavg()
    report["total_wall_s"] = time.perf_counter() - t0
    path = Path(args.json)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2, default=_json_default))
    print(f"\nload average at start {report['loadavg_start']}, at end {report['loadavg_end']}; "
          f"total {report['total_wall_s']:.0f} s; figures written to {path}")
    return 0


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    try:
        from omegaconf import OmegaConf

        return OmegaConf.to_container(o, resolve=True)
    except Exception:
        return str(o)


if __name__ == "__main__":
    sys.exit(main())
