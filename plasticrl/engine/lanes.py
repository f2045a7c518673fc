"""Lanes: the population kernel vectorised across trials (issue 13).

The rule sweeps a policy's synapses in a fixed order, its recurrent state carried from synapse to
synapse: a serial chain of dependent divisions that bounds the *latency* of one trial. Independent
trials have no such chain between them, so here ``L`` trials (``lanes``, a build-time constant) advance
in lockstep, one per SIMD lane: every step of every lane runs the same instructions on its own
environment state, policy weights, rule state and random stream. The chain stays serial *within* a
lane; the lanes are the vector.

This module is the lockstep worker only: lanes, refill, masking. Every equation it runs (the task
family's step and observation, the policy's forward pass, argmax and output layer, the rule's sweeps,
ordered and synchronous) is the scalar kernel's own source, written once against the generic vocabulary
of :mod:`plasticrl.kernels.simd.generic` and compiled here for a :class:`~plasticrl.kernels.simd.LaneVec`.

Layout. Every per-trial quantity is a row of a 2-D array ``[rows, L]`` with the lanes innermost and
contiguous (structure of arrays): the policy weights ``W[n_out * n_in, L]``, the environment state
``S[MAX_STATE, L]``, the physics of each lane's current level ``P[n_params, L]``, the inputs
``U[n_in, L]``, ``net``/``out`` ``[n_out, L]``, the rule's weights ``WR[n_w, L]``, Eq. 1's histories
``[n_syn * m, L]``, a synchronous rule's per-synapse states ``Y[n_syn, L]``.

Refill. A lane whose episode ends resets in place and goes on. A lane whose trial ends writes its
outputs and takes the next job from one job counter shared by all threads (an atomic fetch-and-add),
so lanes do not idle while long trials finish; a lane with no job left is masked (it keeps stepping
harmlessly, writes nothing, and its per-lane libm calls are skipped). A job's numbers depend only on
the job, never on its lane, thread or neighbours: results are independent of the thread count.

Exactness (``fast=False``). Each lane performs the scalar kernel's floating-point operations in the
same order (vector ``fadd/fmul/fdiv/fabs/fcmp/select`` are lane-wise IEEE operations; numba enables no
fast-math, so LLVM neither reassociates nor fuses), and the transcendentals are libm's, called once per
live lane (``np.tanh``, ``np.cos``, ``np.sin``). So returns, steps, final weights and tie logs are
byte-identical to :func:`plasticrl.engine.simulate.population_kernel`'s.

``fast=True`` (``lanes_fast``) replaces libm by vectorised Cephes-style approximations
(:mod:`plasticrl.kernels.simd.math`, at most 2 ulp from libm). Every lane
always runs the same arithmetic (no scalar remainder path: spare lanes are padded and masked), so it
is deterministic across threads, chunkings and lane assignment, but not identical to the scalar kernel.

Both rule updates run here: the ordered (asynchronous) sweep, serial over synapses and vector over
trials, and the synchronous one (``rule.update=sync``), whose per-synapse states are rows too.
"""

from functools import lru_cache

import numba
import numpy as np
from numba import njit, prange

from plasticrl.errors import ConfigError
from plasticrl.kernels.envs.core import ACROBOT, CART_POLE, MAX_STATE, MOUNTAIN_CAR, env_observe, env_reset, env_step
from plasticrl.kernels.envs.family import FamilyHandle
from plasticrl.kernels.policy import ARGMAX_NET, best_first, nth_best, output_activation, policy_forward, tie_pick
from plasticrl.kernels.rng import stream_seed
from plasticrl.kernels.rule_form import RuleFormHandle, spec_switches
from plasticrl.kernels.rule import RESET_EPISODE, RESET_STEP, RESET_SYNAPSE, UPDATE_ASYNC, presynaptic, rule_update
from plasticrl.kernels.simd import REGISTER, fetch_add, vany, vload, vsplat, vstore, vwhere, vzero, width_of

__all__ = ["LANES", "LANE_CHOICES", "lanes_kernel"]

LANE_CHOICES = (4, 8, 16)  # the widths measured (any width >= 1 builds)
LANES = 8  # the default width (evaluation.kernel=lanes)

# rows of the per-lane scratch array X[N_X, L]
X_Y, X_TOTAL, X_DONE, X_A, X_NB, X_BEST = range(6)
N_X = 6
_NJ = dict(error_model="numpy")


@njit(**_NJ)
def _episode_start(FORM, RESET, l, F, I, U, st, task, reset_policy):
    """Lane ``l`` starts its episode ``ep[l]``: the scalar trial's episode prologue, for one lane.
    ``F``, ``I``: the lane machine's float and int arrays (:func:`_lane_worker`)."""
    W, WR, S, P, OPREV, X, H, Y = F
    job, ep, lvl, t, t_trial, n_tie = I
    levels = task.levels
    lv = (ep[l] // task.block) % levels.shape[0]
    lvl[l] = lv
    params = levels[lv]
    for i in range(params.shape[0]):
        P[i, l] = params[i]
    for i in range(MAX_STATE):
        st[i] = S[i, l]
    env_reset(task.family, st, params)
    for i in range(MAX_STATE):
        S[i, l] = st[i]
    n_out = OPREV.shape[0]
    if reset_policy:
        for j in range(n_out):
            OPREV[j, l] = 0.0
    if RESET == RESET_EPISODE:
        X[X_Y, l] = 0.0
        for s in range(Y.shape[0]):
            Y[s, l] = 0.0
    if FORM == 1:  # Eq. 1's histories (async or sync) start at zero each episode
        for h in H:
            for s in range(h.shape[0]):
                h[s, l] = 0.0
    d = task.obs_idx.shape[0]
    env_observe(task.family, st, task.obs_idx, task.obs_center, task.obs_half, U[:, l])
    U[d, l] = 1.0
    for j in range(n_out):
        U[d + 1 + j, l] = OPREV[j, l]
    X[X_TOTAL, l] = 0.0
    t[l] = 0


@njit(**_NJ)
def _take_job(FORM, RESET, l, counter, F, I, U, st, rng, task, rule, W_rules, job_row, job_rule, job_trial, seed):
    """Lane ``l`` takes the next job of the shared list, or is masked when none is left; True if it took one."""
    W, WR, S, P, OPREV, X, H, Y = F
    job, ep, lvl, t, t_trial, n_tie = I
    j = fetch_add(counter, 1)
    if j >= job_row.shape[0]:
        job[l] = -1
        return False
    job[l] = j
    for s in range(W.shape[0]):
        W[s, l] = rule.init_weight
    w = W_rules[job_row[j]]
    for i in range(WR.shape[0]):
        WR[i, l] = w[i]
    rng[l] = stream_seed(seed, job_rule[j], job_trial[j])
    for i in range(MAX_STATE):
        S[i, l] = 0.0
    for i in range(OPREV.shape[0]):
        OPREV[i, l] = 0.0
    X[X_Y, l] = 0.0
    for s in range(Y.shape[0]):
        Y[s, l] = 0.0
    ep[l] = 0
    t_trial[l] = 0
    n_tie[l] = 0
    _episode_start(FORM, RESET, l, F, I, U, st, task, rule.reset_policy_state)
    return True


@njit(inline="always", **_NJ)
def _lane_worker(FAMILY, FORM, ARGMAX, PRE, RESET, OUTPUT, UPDATE, FAST, D, N_OUT, z, task, rule, W_rules, jobs,
                 n_episodes, seed, out, counter):
    """One thread's lane machine: ``L`` trials in lockstep (``z``'s width), refilled from the shared job
    counter until it runs dry. Every equation is the scalar kernel's own generic source, called on lane rows.

    Inlined into each specialised entry (:func:`_lanes_entry`), where the upper-case switches, the family and
    the shape (``D`` observed variables, ``N_OUT`` actions) are constants, as in the scalar kernel's
    ``_trial``: the rule's and the env's dispatch build the one form and family of the spec."""
    job_row, job_rule, job_trial, scripts, n_scripts = jobs  # a JobList and a Jobs (plasticrl.engine.simulate)
    returns, steps, final, logs, n_logs = out
    SYNC = UPDATE != UPDATE_ASYNC
    RECUR = RESET != RESET_SYNAPSE and RESET != RESET_STEP
    EACH = RESET == RESET_SYNAPSE
    L = width_of(z)
    n_out, d = N_OUT, D
    family, levels = FAMILY, task.levels
    n_in = d + 1 + n_out
    n_syn = n_out * n_in
    # local copies of constant length, as in the scalar kernel
    rows = np.empty(n_syn, dtype=np.int64)
    cols = np.empty(n_syn, dtype=np.int64)
    rows[:] = rule.rows
    cols[:] = rule.cols
    m = rule.window if FORM == 1 else 1
    max_steps, reward_scale = task.max_steps, task.reward_scale

    W = np.zeros((n_out * n_in, L))
    WR = np.zeros((W_rules.shape[1], L))
    S = np.zeros((MAX_STATE, L))
    P = np.zeros((levels.shape[1], L))
    U = np.zeros((n_in, L))
    UN = np.zeros((n_in, L))
    PREV = np.zeros((n_in, L))
    PREN = np.zeros((n_in, L))
    NET = np.zeros((n_out, L))
    OUT = np.zeros((n_out, L))
    NETN = np.zeros((n_out, L))
    OUTN = np.zeros((n_out, L))
    OPREV = np.zeros((n_out, L))
    nh = n_syn * m if FORM == 1 and not SYNC else 0
    HP = np.zeros((nh, L))  # Eq. 1's histories (plasticrl.kernels.rule.push_history), rows s * m + lag
    HQ = np.zeros((nh, L))
    HT = np.zeros((nh, L))
    HR = np.zeros((m, L))
    ms = m if FORM == 1 and SYNC else 0
    GP = np.zeros((ms * n_in, L))  # sync Eq. 1's histories, lag-major (plasticrl.kernels.rule.sync_push_history)
    GQ = np.zeros((ms * n_out, L))
    GT = np.zeros((ms * n_syn, L))
    XS = np.zeros((n_in if FORM == 1 and SYNC else 0, L))
    Y = np.zeros((n_syn if SYNC else 0, L))  # sync: every synapse's own rule state
    X = np.zeros((N_X, L))
    T = np.zeros((3, L))  # the transcendentals' scratch (plasticrl.kernels.simd.generic)
    st = np.zeros(MAX_STATE)
    job = np.full(L, -1, dtype=np.int64)
    ep = np.zeros(L, dtype=np.int64)
    lvl = np.zeros(L, dtype=np.int64)
    t = np.zeros(L, dtype=np.int64)
    t_trial = np.zeros(L, dtype=np.int64)
    n_tie = np.zeros(L, dtype=np.int64)
    rng = np.zeros(L, dtype=np.uint64)
    F = (W, WR, S, P, OPREV, X, (HP, HQ, HT, HR, GP, GQ, GT), Y)
    I = (job, ep, lvl, t, t_trial, n_tie)
    mc = (FAST, T, job)  # libm once per live lane, or the fast vector forms

    n_active = 0
    for l in range(L):
        if _take_job(FORM, RESET, l, counter, F, I, U, st, rng, task, rule, W_rules, job_row, job_rule, job_trial,
                     seed):
            n_active += 1
        else:  # a spare lane (fewer jobs than lanes) steps harmlessly from a fresh start, writing nothing
            for s in range(n_out * n_in):
                W[s, l] = rule.init_weight
            _episode_start(FORM, RESET, l, F, I, U, st, task, True)

    while n_active > 0:
        # the policy on [obs_t, 1, o_{t-1}], the argmax and its ties
        policy_forward(W, U, NET, OUT, z, mc)
        V = NET if ARGMAX == ARGMAX_NET else OUT
        best, nb, a = best_first(V, z)
        if vany(nb > 1.0):  # per lane: the script's choice or a draw from the lane's own stream
            vstore(X, X_A, a)
            vstore(X, X_NB, nb)
            vstore(X, X_BEST, best)
            for l in range(L):
                jj = job[l]
                if jj < 0 or X[X_NB, l] <= 1.0:
                    continue
                pick = tie_pick(scripts[jj], n_scripts[jj], rng[l:l + 1], logs[jj], n_tie[l], t_trial[l],
                                int(X[X_NB, l]))
                n_tie[l] += 1
                X[X_A, l] = float(nth_best(V[:, l], X[X_BEST, l], pick))
            a = vload(X, X_A, z)
        output_activation(OUT, a, OUTPUT, z)

        # the environment, then [obs_{t+1}, 1, o_t], the presynaptic values and the rule
        r, done = env_step(family, S, a, P, z, mc)
        vstore(X, X_DONE, vwhere(done, 1.0, 0.0))
        vstore(X, X_TOTAL, vload(X, X_TOTAL, z) + r)
        rs = r / reward_scale
        for l in range(L):
            t[l] += 1
            t_trial[l] += 1
        env_observe(family, S, task.obs_idx, task.obs_center, task.obs_half, UN, z, mc)
        vstore(UN, d, vsplat(1.0, z))
        for j in range(n_out):
            vstore(UN, d + 1 + j, vload(OUT, j, z))
        presynaptic(U, OUT, d, PRE, PREV, z)
        y = vload(X, X_Y, z)
        if RESET == RESET_STEP:
            y = vsplat(0.0, z)
        y = rule_update(FORM, UPDATE, RECUR, EACH, ARGMAX, OUTPUT, PRE, W, Y, rows, cols, UN, d, PREV, OUT, (PREN, NETN, OUTN),
                        (HP, HQ, HT, HR), (GP, GQ, GT, XS), rs, WR, y, rule.modulated, rule.normalise, z, mc)
        vstore(X, X_Y, y)

        # next input; a lane whose episode ended starts the next one, or its next job
        U, UN = UN, U
        for l in range(L):
            if X[X_DONE, l] == 0.0 and t[l] < max_steps:
                continue
            jj = job[l]
            if jj < 0:  # a masked lane: keep it stepping harmlessly
                _episode_start(FORM, RESET, l, F, I, U, st, task, True)
                continue
            for j in range(n_out):
                OPREV[j, l] = OUT[j, l]
            e = ep[l]
            returns[jj, e] = X[X_TOTAL, l]
            steps[jj, e] = t[l]
            ep[l] = e + 1
            if e + 1 < n_episodes:
                _episode_start(FORM, RESET, l, F, I, U, st, task, rule.reset_policy_state)
                continue
            for s in range(n_out * n_in):
                final[jj, s] = W[s, l]
            n_logs[jj] = n_tie[l] if n_tie[l] <= logs.shape[1] else -1
            if not _take_job(FORM, RESET, l, counter, F, I, U, st, rng, task, rule, W_rules, job_row, job_rule,
                             job_trial, seed):
                n_active -= 1
                _episode_start(FORM, RESET, l, F, I, U, st, task, True)


@lru_cache(maxsize=None)
def _lanes_entry(L: int, FAST: int, R: int, spec):
    """The parallel entry of width ``L`` for one ``spec``, compiled once per spec, width and mode and cached on
    disk, as the scalar kernel is once per spec. The closure captures ints (and an outside family's handle).

    Specialised, the lane machine builds the spec's one rule form and task family. With the switches at run
    time, one compilation for every spec, mountain car's Eq. 3 population ran at 0.55-0.75x (exact) and
    0.4-0.5x (fast) of this (``benchmarks/ab_lanes.py``, docs/results/bench/inline.md); the cold compile of
    one spec takes about half as long as the all-forms machine's."""
    NW = max(1, int(numba.config.NUMBA_NUM_THREADS))  # workers; those past the running threads find no job left
    FAMILY = spec.family  # an int, or an outside family's handle (numba specialises on its type)
    FORM, ARGMAX, PRE, RESET, OUTPUT, UPDATE = spec_switches(spec)
    if len(spec.shape) != 2:
        raise ValueError(f"the lanes kernel needs KernelSpec.shape = (observed variables, actions), got {spec.shape!r}")
    D, N_OUT = (int(v) for v in spec.shape)

    @njit(parallel=True, cache=True, error_model="numpy")
    def run(task, rule, W_rules, jobs, n_episodes, seed, out):
        if task.n_actions != N_OUT or task.obs_idx.shape[0] != D or rule.rows.shape[0] != N_OUT * (D + 1 + N_OUT):
            raise ValueError("the task's shape differs from the kernel's (KernelSpec.shape)")
        final, n_logs = out[2], out[4]
        J = jobs[0].shape[0]
        if J == 0:
            return
        if n_episodes <= 0:
            for j in range(J):
                for s in range(final.shape[1]):
                    final[j, s] = rule.init_weight
                n_logs[j] = 0
            return
        counter = np.zeros(1, dtype=np.int64)
        for w in prange(min(NW, J)):
            _lane_worker(FAMILY, FORM, ARGMAX, PRE, RESET, OUTPUT, UPDATE, FAST, D, N_OUT, vzero(L, R), task, rule,
                         W_rules, jobs, n_episodes, seed, out, counter)

    return run


@lru_cache(maxsize=None)
def lanes_kernel(spec, lanes: int = LANES, fast: bool = False, register: int = REGISTER):
    """The lane-batched population kernel for ``spec`` (a :class:`plasticrl.engine.simulate.KernelSpec`).

    A drop-in replacement of :func:`plasticrl.engine.simulate.population_kernel`: the returned
    ``kernel(task, rule, W_rules, jobs, n_episodes, seed, out)`` takes the same arguments, fills the same outputs and, with
    ``fast=False``, gives byte-identical numbers. ``lanes`` trials run in lockstep per thread (one
    vector lane each); every thread pulls jobs from one shared counter, so results never depend on the
    thread count. ``fast=True`` (lanes_fast) uses vectorised approximations of tanh/cos/sin:
    deterministic, not identical to the scalar kernel (``docs/lanes.md``). ``register``: doubles per
    SIMD register chunk (4 = ymm, measured faster here than 8 = zmm).

    The numba kernel behind it (``kernel.numba``, for ``inspect_asm``; the lane machine
    ``plasticrl.engine.lanes._lane_worker`` is inlined into it) is compiled once per spec and ``(lanes, fast,
    register)`` and cached on disk, the spec's switches, family and shape its constants, as in
    :func:`plasticrl.engine.simulate.population_kernel`; ``kernel`` itself is a thin Python function. A family from
    outside the package is a handle of its own type, compiled the same way.
    """
    FAMILY = spec.family
    FORM, ARGMAX, PRE, RESET, OUTPUT, UPDATE = spec_switches(spec)
    vals = (FAMILY, FORM, ARGMAX, PRE, RESET, OUTPUT, UPDATE)
    if not isinstance(FORM, RuleFormHandle) and FORM not in (1, 2, 3, 4, 5):
        raise ValueError(f"the lanes kernel runs rule forms 1 to 5 and outside ones, got form {FORM}")
    if not isinstance(FAMILY, FamilyHandle) and FAMILY not in (MOUNTAIN_CAR, ACROBOT, CART_POLE):
        raise ConfigError("task.family", f"unknown task family {FAMILY}")
    L = int(lanes)
    if L < 1:
        raise ValueError(f"lanes must be >= 1, got {lanes}")
    R = int(register)
    if R < 1:
        raise ValueError(f"register must be >= 1 doubles, got {register}")
    entry = _lanes_entry(L, 1 if fast else 0, R, spec)

    def run_jobs(task, rule, W_rules, jobs, n_episodes, seed, out):
        entry(task, rule, W_rules, jobs, n_episodes, seed, out)

    run_jobs.numba = entry
    run_jobs.spec, run_jobs.lanes, run_jobs.fast, run_jobs.register = spec, L, bool(fast), R
    run_jobs.__doc__ = f"lanes kernel (spec {tuple(vals)}, {L} lanes in chunks of {R}, {'fast' if fast else 'exact'})"
    return run_jobs
