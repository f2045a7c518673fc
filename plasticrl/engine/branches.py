"""Branch-exact trials: the tie-break branches of a rule's trials, simulated once each.

The only randomness in an RL trial is the argmax tie-break (Section 3.5): the trial's stream is
drawn from only when outputs tie. So two trials of one rule that choose alike at every tie are
identical, step for step, and a trial's *branch* is the sequence of its choices at its ties. The
kernel logs every tie (:meth:`plasticrl.engine.simulate.Simulator.run_jobs`: step, outputs tied, choice) and
can be handed a *script* of choices for the first ties.

* :func:`memo_plan` (``evaluation.memo=true``): a trial whose own stream draws, at every tie of an
  already simulated trial of the same rule, that trial's choices is not simulated: its rows are
  copied. Trials are simulated in waves (each wave one parallel kernel call); a wave takes, per rule,
  one pending trial per distinct point where the pending trials leave the known branches (the first
  wave, with nothing known, also fills idle threads with further trials). Which trials are simulated
  depends on the thread count; the numbers never do.
* :func:`expected_returns` (``task.fitness.mode=expected``): the exact expectation over the tie-break
  distribution, by enumerating the branch tree with scripts. A tie among ``k`` outputs splits a branch
  into ``k`` children of probability ``1/k``; a branch's probability is the product over its ties.
  Past ``max_branches`` leaves (or a branch with more ties than the log holds) the rest of the
  probability mass is estimated from ``fallback_trials`` sampled trials, and the result says so.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from plasticrl.kernels.rng import randint, stream_seed


@njit(cache=True)
def streams(seed, first_rule, first_trial, P, T):
    """``stream_seed(seed, first_rule + i, first_trial + k)`` for every rule ``i`` and trial ``k``."""
    out = np.empty((P, T), dtype=np.uint64)
    for i in range(P):
        for k in range(T):
            out[i, k] = stream_seed(seed, first_rule + i, first_trial + k)
    return out


@njit(cache=True)
def match_branch(stream, logs, n_logs, known):
    """Replay the ties of the known trials ``known`` (rows of ``logs``) with the stream ``stream``.

    Returns ``(match, s, q, c)``: ``match`` is the first known trial whose every tie this stream
    chooses alike (-1 if none); otherwise ``(s, q, c)`` names the known trial with the longest common
    prefix, the tie ``q`` where the stream leaves it and the choice ``c`` it draws there.
    """
    rng = np.empty(1, dtype=np.uint64)
    best_s, best_q, best_c = -1, -1, -1
    for a in range(known.shape[0]):
        s = known[a]
        n = n_logs[s]
        if n < 0:  # its ties outgrew the log: not known in full
            continue
        rng[0] = stream
        q = 0
        while q < n:
            c = randint(rng, logs[s, q, 1])
            if c != logs[s, q, 2]:
                if q > best_q:
                    best_s, best_q, best_c = s, q, c
                break
            q += 1
        if q == n:
            return s, s, n, -1
    return -1, best_s, best_q, best_c


@njit(cache=True)
def match_all(st, pending, logs, n_logs, known_ptr, known_idx):
    """:func:`match_branch` for every pending trial: ``out[i, k] = (match, s, q, c)``; rule ``i``'s known
    trials are ``known_idx[known_ptr[i]:known_ptr[i + 1]]``."""
    P, T = st.shape
    out = np.full((P, T, 4), -1, dtype=np.int64)
    for i in range(P):
        known = known_idx[known_ptr[i]:known_ptr[i + 1]]
        if known.shape[0] == 0:
            continue
        for k in range(T):
            if pending[i, k]:
                m, s, q, c = match_branch(st[i, k], logs, n_logs, known)
                out[i, k, 0], out[i, k, 1], out[i, k, 2], out[i, k, 3] = m, s, q, c
    return out


def _concat(chunks):
    """The rows of several :class:`plasticrl.engine.simulate.Jobs` as one (the same tuple type)."""
    kind = type(chunks[0])
    return kind(*(np.concatenate([getattr(c, f) for c in chunks], axis=0) for f in kind._fields))


def distinct_branches(jobs, rows) -> int:
    """How many distinct branches the simulated trials ``rows`` of one rule took: their choices at
    every tie, or (for a trial with more ties than its log holds) its rows of returns, steps and
    final weights."""
    seen = set()
    for r in rows:
        n = jobs.n_logs[r]
        if n >= 0:
            seen.add(("ties",) + tuple(jobs.logs[r, :n, 2].tolist()))
        else:
            seen.add((jobs.returns[r].tobytes(), jobs.steps[r].tobytes(), jobs.final[r].tobytes()))
    return len(seen)


def memo_plan(run_jobs, max_ties: int, W: np.ndarray, T: int, E: int, seed: int, first_trial: int, first_rule: int):
    """Every trial of every rule, each distinct branch simulated about once.

    ``run_jobs``: the job runner (:meth:`plasticrl.engine.simulate.Simulator.run_jobs`'s signature), called once
    per wave; ``max_ties``: the ties its logs keep.

    Returns ``(jobs, source[P, T], branches[P], simulated)``: trial ``k`` of rule ``i`` is row
    ``source[i, k]`` of ``jobs``.
    """
    import numba

    P = W.shape[0]
    threads = max(1, numba.get_num_threads())
    st = streams(np.uint64(int(seed) % 2**64), int(first_rule), int(first_trial), P, T)
    source = np.full((P, T), -1, dtype=np.int64)
    known: list[list[int]] = [[] for _ in range(P)]
    pending = [list(range(T)) for _ in range(P)]
    chunks, n_done = [], 0
    logs = np.zeros((0, max_ties, 3), dtype=np.int64)
    n_logs = np.zeros(0, dtype=np.int64)
    wave = 0
    while any(pending):
        mask = np.zeros((P, T), dtype=np.bool_)
        for i in range(P):
            mask[i, pending[i]] = True
        ptr = np.cumsum([0] + [len(x) for x in known]).astype(np.int64)
        idx = np.asarray([j for x in known for j in x], dtype=np.int64)
        res = match_all(st, mask, logs, n_logs, ptr, idx)
        picks, spare = [], []
        for i in range(P):
            still, sigs = [], set()
            for k in pending[i]:
                m, s_, q, c = res[i, k]
                if m >= 0:
                    source[i, k] = m
                    continue
                sig = (s_, q, c) if known[i] else None
                still.append(k)
                (spare if sig in sigs else picks).append((i, k))
                sigs.add(sig)
            pending[i] = still
        if not picks:
            break
        if wave == 0:  # nothing known yet: idle threads take further trials (likely another branch)
            picks += spare[: max(0, threads - len(picks))]
        wave += 1
        rows = np.array([i for i, _ in picks], dtype=np.int64)
        ks = np.array([k for _, k in picks], dtype=np.int64)
        jobs = run_jobs(W, rows, rows + first_rule, ks + first_trial, E, seed)
        chunks.append(jobs)
        logs, n_logs = np.concatenate([logs, jobs.logs]), np.concatenate([n_logs, jobs.n_logs])
        for j, (i, k) in enumerate(picks):
            source[i, k] = n_done + j
            known[i].append(n_done + j)
            pending[i].remove(k)
        n_done += len(picks)
    jobs = _concat(chunks)
    branches = np.array([distinct_branches(jobs, known[i]) for i in range(P)], dtype=np.int64)
    return jobs, source, branches, n_done


class Expected(NamedTuple):
    """:func:`expected_returns`' result per rule ``i``."""

    returns: np.ndarray  # float64 [P, E]: the expected return of each episode
    branches: np.ndarray  # int64 [P]: leaves enumerated
    capped: np.ndarray  # bool [P]: the tree was cut (max_branches, or a branch with more ties than the log holds)
    leaves: list  # per rule: [(probability, returns[E], choices)] of every enumerated leaf


def expected_returns(run_jobs, max_ties: int, W: np.ndarray, E: int, seed: int, first_rule: int = 0, max_branches: int = 64,
                     fallback_trials: int = 5, fallback_first_trial: int = 0) -> Expected:
    """The exact expectation of each episode's return over the tie-break distribution, per rule.

    ``run_jobs``, ``max_ties``: the job runner and the ties its logs keep, as for :func:`memo_plan`
    (:meth:`plasticrl.engine.simulate.Simulator.run_jobs` and ``Simulator.max_ties``)."""
    P, M = W.shape[0], int(max_ties)
    leaves: list[list] = [[] for _ in range(P)]
    capped = np.zeros(P, dtype=bool)
    frontier = [(i, ()) for i in range(P)]  # (rule, choices at the first ties); the later ties take choice 0
    count = np.ones(P, dtype=np.int64)  # leaves found or queued per rule
    while frontier:
        scripts = np.zeros((len(frontier), M), dtype=np.int64)
        for j, (_, pre) in enumerate(frontier):
            scripts[j, : len(pre)] = pre
        rows = np.array([i for i, _ in frontier], dtype=np.int64)
        jobs = run_jobs(W, rows, rows + first_rule, np.zeros(len(rows), dtype=np.int64), E, seed, scripts,
                            np.full(len(rows), M, dtype=np.int64))
        nxt = []
        for j, (i, pre) in enumerate(frontier):
            n = int(jobs.n_logs[j])
            if n < 0:  # more ties than the log: the ties past it were drawn, not enumerated
                capped[i] = True
                n = M
            tied = jobs.logs[j, :n, 1]
            choices = jobs.logs[j, :n, 2]
            leaves[i].append((float(np.prod(1.0 / tied)), jobs.returns[j].copy(), tuple(choices.tolist())))
            for q in range(len(pre), n):  # every first deviation after the script
                for c in range(1, int(tied[q])):
                    if count[i] >= max_branches:
                        capped[i] = True
                        break
                    count[i] += 1
                    nxt.append((i, tuple(choices[:q].tolist()) + (c,)))
        frontier = nxt
    out = np.zeros((P, E))
    for i in range(P):
        mass = sum(p for p, _, _ in leaves[i])
        out[i] = sum(p * r for p, r, _ in leaves[i])
        if capped[i] and mass < 1.0:
            # the rest of the mass: sampled trials whose branch is not among the leaves
            jobs_i = run_jobs(W[i : i + 1], np.zeros(fallback_trials, dtype=np.int64), np.full(fallback_trials, first_rule + i),
                                  np.arange(fallback_trials) + fallback_first_trial, E, seed)
            known = {ch for _, _, ch in leaves[i]}
            outside = [k for k in range(fallback_trials)
                       if jobs_i.n_logs[k] < 0 or tuple(jobs_i.logs[k, : jobs_i.n_logs[k], 2].tolist()) not in known]
            rest = jobs_i.returns[outside].mean(axis=0) if outside else jobs_i.returns.mean(axis=0)
            out[i] += (1.0 - mass) * rest
    return Expected(out, np.array([len(x) for x in leaves], dtype=np.int64), capped, leaves)
