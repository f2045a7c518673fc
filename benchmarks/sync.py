"""Section ``sync``: synchronous (z^-n) rules against the paper's ordered asynchronous update (issue 14).

1. *Trial*: agent-steps/s of one RL trial on ONE thread, per task at the paper's sizes (partial
   observability: 10 to 18 synapses), for three readings timed interleaved in one process:
   ``async`` (the paper's default: ``state_reset=step``, ``output=tanh``), ``async, same switches``
   (``state_reset=episode``, ``output=onehot``) and ``sync`` (``rule.update=sync`` with those switches),
   each on a seeded random rule whose episodes last about as long in every reading (:func:`matched_rules`;
   on cart pole random rules fail within ~10-100 steps, so episode resets weigh there).
   Target: sync not slower than either (ratio >= 1.0).
2. *Sweep*: the rule sweep alone (one step's update of every synapse) against the number of synapses, 15
   to 10,000, on synthetic policies (random ``W[n_out, n_in]``, pre, post): ``sweep_eq*`` (async, the
   state carried synapse to synapse through the order arrays) against ``sync_eq*`` (dense, in memory
   order), each called ``R`` times inside one numba loop so that no Python call is timed; Eq. 1 (window 3)
   includes its history push. Target: sync >= 3x async from 256 synapses on.
3. *Vectorisation*: the packed AVX instructions in the machine code of the sweeps and of the trial
   kernels (numba ``inspect_asm``/``inspect_llvm`` of fresh, uncached compilations).

    .venv/bin/python benchmarks/sync.py [--quick] [--json out.json]

Ratios are medians of interleaved repetitions; the load average is printed before and after.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time

import numpy as np
from harness import ROOT, TASKS, others, rate, set_threads, table, timed, verdict
from numba import njit

from plasticrl.kernels.rule import push_history, sweep_eq1, sweep_eq2, sweep_eq3, sync_eq1, sync_eq2, sync_eq3, sync_push_history

TARGET_TRIAL = 1.0  # sync / async agent-steps/s, every task
TARGET_SWEEP = 3.0  # sync / async sweep time, at >= 256 synapses
SHAPES = ((3, 5), (4, 8), (8, 8), (8, 16), (16, 16), (16, 32), (32, 32), (64, 64), (100, 100))
READINGS = {
    "async": dict(),
    "async_same": dict(state_reset="episode", output="onehot"),
    "sync": dict(update="sync", state_reset="episode", output="onehot"),
}


# -- 2. the sweeps alone, R calls in one numba loop ------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _async3(R, Wf, rows, cols, pre, post, w):
    y = 0.0
    for i in range(R):
        y = sweep_eq3(Wf, rows, cols, pre, post, 0.3, w, y, False)
    return y


@njit(cache=True, error_model="numpy")
def _sync3(R, W, Y, pre, post, w):
    for i in range(R):
        sync_eq3(W, Y, pre, post, 0.3, w, True)
    return Y[0]


@njit(cache=True, error_model="numpy")
def _async2(R, Wf, rows, cols, pre_n, post_n, pre, post, w):
    y = 0.0
    for i in range(R):
        y = sweep_eq2(Wf, rows, cols, pre_n, post_n, pre, post, 0.3, w, y, False)
    return y


@njit(cache=True, error_model="numpy")
def _sync2(R, W, Y, pre_n, post_n, pre, post, w):
    for i in range(R):
        sync_eq2(W, Y, pre_n, post_n, pre, post, 0.3, w, True)
    return Y[0]


@njit(cache=True, error_model="numpy")
def _async1(R, Wf, rows, cols, pre_n, post_n, pre, post, Hpre, Hpost, Htheta, Hr, w):
    y = 0.0
    for i in range(R):
        push_history(Hpre, Hpost, Htheta, Hr, rows, cols, pre, post, Wf, 0.3)
        y = sweep_eq1(Wf, rows, cols, pre_n, post_n, Hpre, Hpost, Htheta, Hr, w, y, False)
    return y


@njit(cache=True, error_model="numpy")
def _sync1(R, W, Y, X, pre_n, post_n, pre, post, Gpre, Gpost, Gtheta, Hr, w):
    for i in range(R):
        sync_push_history(Gpre, Gpost, Gtheta, Hr, pre, post, W, 0.3)
        sync_eq1(W, Y, X, pre_n, post_n, Gpre, Gpost, Gtheta, Hr, w, True)
    return Y[0]


def _sweep_calls(form: int, n_out: int, n_in: int, seed: int = 0):
    """``(async(R), sync(R))`` closures over fresh random arrays of one synthetic policy."""
    rng = np.random.default_rng(seed)
    m = 3
    W = rng.normal(size=(n_out, n_in))
    Wa, Ws, Y = W.reshape(-1).copy(), W.reshape(-1).copy(), np.zeros(n_out * n_in)  # flat, as the kernels hold them
    pre, pre_n = rng.normal(size=n_in), rng.normal(size=n_in)
    post, post_n = np.tanh(rng.normal(size=n_out)), np.tanh(rng.normal(size=n_out))
    rows = np.repeat(np.arange(n_out), n_in).astype(np.int64)
    cols = np.tile(np.arange(n_in), n_out).astype(np.int64)
    S = n_out * n_in
    if form == 3:
        w = rng.uniform(-1, 1, 6)
        return (lambda R: _async3(R, Wa, rows, cols, pre, post, w)), (lambda R: _sync3(R, Ws, Y, pre, post, w))
    if form == 2:
        w = rng.uniform(-1, 1, 8)
        return ((lambda R: _async2(R, Wa, rows, cols, pre_n, post_n, pre, post, w)),
                (lambda R: _sync2(R, Ws, Y, pre_n, post_n, pre, post, w)))
    w = rng.uniform(-1, 1, 4 * m + 4)
    H = [np.zeros(S * m) for _ in range(3)]
    G = np.zeros(m * n_in), np.zeros(m * n_out), np.zeros(m * S)
    Hra, Hrs, X = np.zeros(m), np.zeros(m), np.zeros(n_in)
    return ((lambda R: _async1(R, Wa, rows, cols, pre_n, post_n, pre, post, *H, Hra, w)),
            (lambda R: _sync1(R, Ws, Y, X, pre_n, post_n, pre, post, *G, Hrs, w)))


def sweep_table(quick: bool) -> dict:
    forms = (3,) if quick else (3, 2, 1)
    reps = 3 if quick else 7
    out, rows = {}, []
    for n_out, n_in in SHAPES:
        S = n_out * n_in
        R = max(200, int((2e6 if quick else 2e7) / S))
        rec = {"n_out": n_out, "n_in": n_in, "calls": R}
        row = [str(S), f"{n_out}x{n_in}"]
        for form in forms:
            fa, fs = _sweep_calls(form, n_out, n_in)
            fa(2), fs(2)  # compile / load
            ta, ts = [], []
            for _ in range(reps):  # interleaved
                t0 = time.perf_counter(); fa(R); ta.append(time.perf_counter() - t0)
                t0 = time.perf_counter(); fs(R); ts.append(time.perf_counter() - t0)
            ratio = float(np.median(np.array(ta) / np.array(ts)))
            ns_a, ns_s = 1e9 * float(np.median(ta)) / (R * S), 1e9 * float(np.median(ts)) / (R * S)
            rec[f"eq{form}"] = {"async_ns_per_synapse": ns_a, "sync_ns_per_synapse": ns_s, "sync_over_async": ratio}
            row += [f"{ns_a:.2f}", f"{ns_s:.2f}", f"{ratio:.1f}x"]
        ok = None if S < 256 else all(rec[f"eq{f}"]["sync_over_async"] >= TARGET_SWEEP for f in forms)
        rec["target_met"] = ok
        row.append(verdict(ok))
        out[str(S)] = rec
        rows.append(row)
    heads = ["synapses", "shape"]
    for form in forms:
        heads += [f"eq{form} async ns/syn", f"eq{form} sync ns/syn", f"eq{form} speed-up"]
    print(table(heads + [f">={TARGET_SWEEP:.0f}x"], rows, "sync sweep: one step's rule update of every synapse, 1 thread "
                "(median of interleaved repetitions; Eq. 1 window 3, history push included)"))
    return out


# -- 1. whole trials ---------------------------------------------------------------------------------------------------


def matched_rules(sims: dict, n_candidates: int, episodes: int = 3, seed: int = 12345, max_abs_weight: float = 50.0) -> dict:
    """Per reading, a seeded U(-1, 1) rule with long episodes *of about the same length in every reading*
    (so that per-episode costs weigh alike): the target is the shortest of the readings' longest mean
    episode lengths (among rules whose policy weights stay within ``max_abs_weight``, see
    ``harness.long_lived_rule``); each reading takes its candidate closest to it. ``{key: (w, length)}``."""
    stats = {}
    for key, sim in sims.items():
        cands = np.random.default_rng(seed).uniform(-1.0, 1.0, (n_candidates, sim.rule.n_weights))
        ro = sim.run(cands, 1, episodes, seed=0)
        length = ro.steps[:, 0, :].mean(axis=1)
        big = np.abs(np.nan_to_num(ro.final_weights, nan=np.inf)).max(axis=(1, 2, 3))
        ok = big <= max_abs_weight
        stats[key] = (cands, length, ok if ok.any() else np.isfinite(big))
    target = min(float(length[ok].max()) for _, length, ok in stats.values())
    out = {}
    for key, (cands, length, ok) in stats.items():
        i = int(np.argmin(np.where(ok, np.abs(length - target), np.inf)))
        out[key] = (cands[i].copy(), float(length[i]))
    return out


def _trial_call(sim, W, E):
    """``fn(i) -> steps``: one trial of ``E`` episodes, one kernel call (no memo planning), seed ``1 + i``."""
    return lambda i: sim.run_jobs(W, [0], [0], [0], E, 1 + i).steps.sum()


def trial_table(args) -> dict:
    import plasticrl
    from plasticrl.engine.simulate import RuleSettings, Simulator

    set_threads(1)
    budget = 0.3 if args.quick else args.numba_time
    reps = 3 if args.quick else 5
    out, rows = {}, []
    for name in TASKS:
        task = plasticrl.make_task(name)
        sims = {key: Simulator(task, RuleSettings(**kw)) for key, kw in READINGS.items()}
        chosen = matched_rules(sims, 50 if args.quick else 500)
        calls, info = {}, {}
        for key, sim in sims.items():
            w, length = chosen[key]
            E = 5 if args.quick else max(5, int(np.ceil(5e4 / max(length, 1.0))))
            W = np.ascontiguousarray(w[None, :])
            calls[key] = _trial_call(sim, W, E)
            calls[key](0)  # warm-up
            info[key] = {"mean_episode_steps": length, "episodes": E, "synapses": sim.n_synapses}
        per = {k: [] for k in READINGS}
        for _ in range(reps):  # interleaved: load hits every reading alike
            for key in READINGS:
                rec, _ = timed(calls[key], budget / reps)
                per[key].append(rec)
        med = {k: float(np.median([r["steps_per_s"] for r in per[k]])) for k in per}
        ratio = {k: float(np.median([s["steps_per_s"] / a["steps_per_s"] for s, a in zip(per["sync"], per[k])]))
                 for k in ("async", "async_same")}
        oth = float(np.median([r["other_cpus"] or 0.0 for k in per for r in per[k]]))
        ok = ratio["async"] >= TARGET_TRIAL and ratio["async_same"] >= TARGET_TRIAL
        out[name] = {"readings": info, "steps_per_s": med, "sync_over": ratio, "other_cpus": oth, "target_met": ok}
        rows.append([name, str(info["sync"]["synapses"]), rate(med["async"]), rate(med["async_same"]), rate(med["sync"]),
                     f"{ratio['async']:.2f}x", f"{ratio['async_same']:.2f}x", others(oth), verdict(ok)])
    print(table(["task", "synapses", "async st/s", "async same st/s", "sync st/s", "sync/async", "sync/same", "others",
                 ">=1.0x"], rows, "sync trial: one RL trial, 1 thread (async: the paper's step/tanh; same: episode/onehot; "
                "sync: rule.update=sync, episode/onehot)"))
    return out


# -- 3. vectorisation evidence -----------------------------------------------------------------------------------------

_PACKED = re.compile(r"\b(v[a-z0-9]+pd)\s+[^\n]*%(ymm|zmm)")
_SCALAR_DIV = re.compile(r"\bvdivsd\b")


def asm_counts(asm: str) -> dict:
    packed = _PACKED.findall(asm)
    return {"packed_ymm": sum(r == "ymm" for _, r in packed), "packed_zmm": sum(r == "zmm" for _, r in packed),
            "vdivpd_packed": sum(op == "vdivpd" for op, _ in packed), "vdivsd_scalar": len(_SCALAR_DIV.findall(asm))}


def ir_counts(ir: str) -> dict:
    return {"vector_body_blocks": len(re.findall(r"^vector\.body[0-9.]*:", ir, re.M)),
            "fdiv_vector": len(re.findall(r"fdiv(?: \w+)* <\d+ x double>", ir))}


def sweep_evidence() -> dict:
    """Fresh (uncached) compilations of each sweep on the types the trial kernel uses."""
    from numba import njit as jit

    rng = np.random.default_rng(0)
    n_out, n_in, m = 3, 5, 3
    W, Y, X = rng.normal(size=n_out * n_in), np.zeros(n_out * n_in), np.zeros(n_in)  # flat, as the kernels hold them
    v_in, v_out = rng.normal(size=n_in), rng.normal(size=n_out)
    rows, cols = np.repeat(np.arange(n_out), n_in), np.tile(np.arange(n_in), n_out)
    S = n_out * n_in
    args = {
        "sweep_eq3": (W, rows, cols, v_in, v_out, 0.3, rng.normal(size=6), 0.0, False),
        "sync_eq3": (W, Y, v_in, v_out, 0.3, rng.normal(size=6), True),
        "sweep_eq2": (W, rows, cols, v_in, v_out, v_in, v_out, 0.3, rng.normal(size=8), 0.0, False),
        "sync_eq2": (W, Y, v_in, v_out, v_in, v_out, 0.3, rng.normal(size=8), True),
        "sweep_eq1": (W, rows, cols, v_in, v_out, np.zeros(S * m), np.zeros(S * m), np.zeros(S * m), np.zeros(m),
                      rng.normal(size=16), 0.0, False),
        "sync_eq1": (W, Y, X, v_in, v_out, np.zeros(m * n_in), np.zeros(m * n_out), np.zeros(m * S), np.zeros(m),
                     rng.normal(size=16), True),
    }
    import plasticrl.kernels.rule as rule

    out = {}
    for name, a in args.items():
        f = jit(error_model="numpy")(getattr(rule, name).py_func)
        f(*a)
        asm, ir = next(iter(f.inspect_asm().values())), next(iter(f.inspect_llvm().values()))
        out[name] = {**asm_counts(asm), **ir_counts(ir)}
    return out


_KERNEL_SCRIPT = r"""
import json, sys, numpy as np
sys.path.insert(0, {root!r})
import plasticrl
from plasticrl.engine.simulate import RuleSettings, Simulator, population_kernel
task = plasticrl.make_task("mountain_car")
res = {{}}
for key, kw in {readings!r}.items():
    sim = Simulator(task, RuleSettings(**kw))
    sim.run_jobs(np.zeros((1, 6)), [0], [0], [0], 1, 0)
    k = population_kernel(sim.spec)
    res[key] = {{"asm": "\n".join(k.inspect_asm().values()), "ir": "\n".join(k.inspect_llvm().values())}}
print(json.dumps(res))
"""


def kernel_evidence() -> dict:
    """The mountain-car trial kernels compiled afresh (a scratch NUMBA_CACHE_DIR, so inspection works)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        code = _KERNEL_SCRIPT.format(root=str(ROOT), readings=READINGS)
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
    if proc.returncode:
        return {"error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "failed"}
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    return {k: {**asm_counts(v["asm"]), **ir_counts(v["ir"])} for k, v in got.items()}


def evidence_table(with_kernels: bool) -> dict:
    out = {"sweeps": sweep_evidence()}
    if with_kernels:
        out["kernels (mountain car)"] = kernel_evidence()
    rows = []
    for group, recs in out.items():
        if "error" in recs:
            rows.append([group, recs["error"], "", "", "", "", ""])
            continue
        for name, c in recs.items():
            rows.append([f"{group}: {name}", c["packed_ymm"], c["packed_zmm"], c["vdivpd_packed"], c["vdivsd_scalar"],
                         c["vector_body_blocks"], c["fdiv_vector"]])
    print(table(["function", "packed ymm ops", "packed zmm ops", "vdivpd (packed)", "vdivsd (scalar)", "vector.body blocks",
                 "fdiv <N x double>"], rows, "vectorisation: machine code (inspect_asm) and LLVM IR (inspect_llvm)"))
    return out


def run(args) -> dict:
    load0 = os.getloadavg()
    print(f"load before {tuple(round(x, 2) for x in load0)}")
    out = {"load_before": load0}
    out["vectorisation"] = evidence_table(with_kernels=not args.quick)
    print()
    out["sweep"] = sweep_table(args.quick)
    print()
    out["trial"] = trial_table(args)
    out["load_after"] = os.getloadavg()
    print(f"load after {tuple(round(x, 2) for x in out['load_after'])}")
    return out


if __name__ == "__main__":  # this section alone, with run.py's options
    from run import main

    raise SystemExit(main(["--sections", "sync", *sys.argv[1:]]))
