"""The online RL trial (Sections 2 and 3.4) as numba kernels, and a population entry point.

A *trial* is a run of ``n_episodes`` episodes on one policy whose weights start at ``init_weight``
(1.0) and carry over from episode to episode; every step the rule updates every synapse. The only
randomness is the argmax tie-break, drawn from the trial's own SplitMix64 stream seeded by
``stream_seed(seed, individual, trial)``, so results are identical whatever the number of threads.

Step ``t`` of an episode: observe ``s_t``; ``net, o_t = policy(W, [obs_t, 1, o_{t-1}])``; act
``a_t = argmax``; the environment returns ``r_{t+1}, s_{t+1}``; for Eq. 1/2 the policy is run once more
on ``[obs_{t+1}, 1, o_t]`` with the unmodified weights; then the rule sweeps all synapses with
``r_{t+1} / reward_scale``. The episode ends at a terminal state or after ``max_steps`` steps.

Kernels take two flat read-only tuples, :class:`~plasticrl.kernels.envs.core.TaskParams` and
:class:`RuleParams`, and write plain output arrays. The switches that are fixed for a whole run (task
family, rule form, argmax, pre-synaptic reading, state reset, output layer, async/sync update:
:class:`KernelSpec`) are compile-time constants: :func:`population_kernel` builds (and numba caches) one kernel per combination,
so no step tests them.
"""

import warnings
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from plasticrl.engine.branches import distinct_branches, memo_plan
from plasticrl.kernels.envs import Task
from plasticrl.kernels.envs.core import MAX_STATE, env_observe, env_reset, env_step
from plasticrl.errors import require
from plasticrl.kernels.simd.generic import LIBM, PORTABLE
from plasticrl.kernels.policy import ARGMAX_NAMES, OUTPUT_NAMES, act, synapse_order
from plasticrl.kernels.rng import stream_seed
from plasticrl.kernels.rule_form import spec_switches
from plasticrl.kernels.rule import (
    ABCD_TANH_WARNING,
    PRE_NAMES,
    RESET_EPISODE,
    RESET_NAMES,
    RESET_STEP,
    RESET_SYNAPSE,
    UPDATE_ASYNC,
    UPDATE_NAMES,
    RuleSettings,
    presynaptic,
    rule_update,
)

__all__ = ["Jobs", "KernelSpec", "RuleParams", "Rollout", "RuleSettings", "Simulator", "population_kernel"]


#: evaluation.kernel: the trial kernels (lanes and scalar give byte-identical numbers); the default is
#: also conf/config.yaml's (tests/test_lanes.py checks they agree)
DEFAULT_KERNEL = "lanes"
KERNELS = (DEFAULT_KERNEL, "scalar", "lanes_fast")
#: evaluation.math: the C library's tanh/sin/cos (whose last bits glibc chooses by CPU feature), or the portable
#: forms (the same numbers on every machine; lanes_fast's); docs/semantics.md, "Determinism across machines"
DEFAULT_MATH = "libm"
MATHS = (DEFAULT_MATH, "portable")


class RuleParams(NamedTuple):
    """What a trial kernel reads of the rule settings (besides the compile-time :class:`KernelSpec`)."""

    rows: np.ndarray  # int64 [S]: output neuron of the s-th synapse in the rule's order
    cols: np.ndarray  # int64 [S]: input column of the s-th synapse
    window: int  # Eq. 1's history length (1 for the other forms)
    init_weight: float
    reset_policy_state: bool  # o_{t-1} := 0 at each episode start
    modulated: bool = False  # ABCD forms: the change times r_{t+1} (rule.modulation=reward)
    normalise: bool = False  # W /= max|W| after every step's update (rule.normalise=max_abs)


class KernelSpec(NamedTuple):
    """The switches fixed for a run; each combination is its own compiled kernel."""

    family: object  # an int (a built-in family) or a FamilyHandle (plasticrl.kernels.envs.family)
    form: object  # an int (a built-in form) or a RuleFormHandle (plasticrl.kernels.rule_form)
    argmax: int
    pre_mode: int
    rule_reset: int
    output: int
    update: int = UPDATE_ASYNC  # rule.update: async (the paper's) | sync (z^-n; plasticrl.kernels.rule.sync_eq3)
    # (observed variables, actions): the kernels' loop lengths as constants (about 15% of a mountain-car
    # trial on the scalar kernel: docs/results/bench/inline.md)
    shape: tuple = ()

    @classmethod
    def of(cls, task: Task, rule: RuleSettings) -> "KernelSpec":
        return cls(task.params.family, rule.form if rule.outside else int(rule.form), ARGMAX_NAMES[rule.argmax], PRE_NAMES[rule.recurrent_pre],
                   RESET_NAMES[rule.state_reset], OUTPUT_NAMES[rule.output], UPDATE_NAMES[rule.update],
                   (int(task.obs_dim), int(task.n_actions)))


@njit(inline="always", error_model="numpy")
def _trial(FAMILY, FORM, ARGMAX, PRE, RESET, OUTPUT, UPDATE, D, N_OUT, MC, task, rule, w, n_episodes, seed, script,
           n_script, returns, steps, final, log, n_log):
    """One RL trial; writes ``returns[e]``, ``steps[e]`` per episode and the final policy weights ``final``.

    Ties. At the ``q``-th tie of the trial (``n`` outputs share the largest value) the choice among
    them is ``script[q]`` when ``q < n_script``, else a draw from the trial's stream. Each tie is
    logged as ``log[q] = (step of the trial, n, choice)``; ``n_log[0]`` is the number of ties, or -1
    when they outgrew ``log`` (the trial's branch is then not known in full). The stream advances only
    at ties, so two trials that choose alike at every tie are identical, step for step
    (:mod:`plasticrl.engine.branches` builds on that).

    Synchronous rules (``UPDATE`` = sync): every synapse keeps its own rule state ``Y[j, k]`` (its own
    output at the previous step; 0 at the trial's start, and at each episode's under ``RESET_EPISODE``;
    never read under ``RESET_SYNAPSE``), and the sweep updates ``W`` in memory order from the same
    pre-update values; ``rule.rows``/``rule.cols`` (the order) are not read.

    Inlined into each specialised population kernel, where the upper-case switches are constants.
    """
    n_out, d = N_OUT, D
    n_in = d + 1 + n_out
    n_syn = n_out * n_in
    obs_center, obs_half = task.obs_center, task.obs_half
    # local copies of constant length: every loop over inputs, outputs and synapses has a compile-time trip count
    obs_idx = np.empty(d, dtype=np.int64)
    obs_idx[:] = task.obs_idx
    rows = np.empty(n_syn, dtype=np.int64)
    cols = np.empty(n_syn, dtype=np.int64)
    rows[:] = rule.rows
    cols[:] = rule.cols
    W = np.full(n_out * n_in, rule.init_weight)  # flat: W[j * n_in + k]
    state = np.zeros(MAX_STATE)
    u = np.zeros(n_in)  # [obs_t, 1, o_{t-1}]
    un = np.zeros(n_in)  # [obs_{t+1}, 1, o_t]
    pre = np.zeros(n_in)
    pre_n = np.zeros(n_in)
    net = np.zeros(n_out)
    out = np.zeros(n_out)
    net_n = np.zeros(n_out)
    out_n = np.zeros(n_out)
    o_prev = np.zeros(n_out)
    m = rule.window if FORM == 1 else 1
    SYNC = UPDATE != UPDATE_ASYNC
    RECUR = RESET != RESET_SYNAPSE and RESET != RESET_STEP  # sync: is the z^-n state read
    nh = n_syn * m if FORM == 1 and not SYNC else 0
    Hpre = np.zeros(nh)  # Eq. 1 histories, synapse-major (plasticrl.kernels.rule.push_history)
    Hpost = np.zeros(nh)
    Htheta = np.zeros(nh)
    Hr = np.zeros(m)
    Y = np.zeros(n_out * n_in if SYNC else 0)  # sync: each synapse's own rule state
    ms = m if SYNC and FORM == 1 else 0
    Gpre = np.zeros(ms * n_in)  # sync Eq. 1 histories, lag-major (plasticrl.kernels.rule.sync_push_history)
    Gpost = np.zeros(ms * n_out)
    Gtheta = np.zeros(ms * n_out * n_in)
    X = np.zeros(n_in if SYNC and FORM == 1 else 0)
    nxt, hist, sync_hist = (pre_n, net_n, out_n), (Hpre, Hpost, Htheta, Hr), (Gpre, Gpost, Gtheta, X)
    rng = np.empty(1, dtype=np.uint64)
    rng[0] = seed
    levels = task.levels
    n_levels = levels.shape[0]
    block, max_steps, reward_scale = task.block, task.max_steps, task.reward_scale
    max_log = log.shape[0]
    n_tie = 0
    t_trial = 0
    y = 0.0
    for ep in range(n_episodes):
        params = levels[(ep // block) % n_levels]
        env_reset(FAMILY, state, params)
        if rule.reset_policy_state:
            o_prev[:] = 0.0
        if RESET == RESET_EPISODE:
            y = 0.0
            Y[:] = 0.0
        if FORM == 1:
            Gpre[:] = 0.0
            Gpost[:] = 0.0
            Gtheta[:] = 0.0
            Hpre[:] = 0.0
            Hpost[:] = 0.0
            Htheta[:] = 0.0
            Hr[:] = 0.0
        env_observe(FAMILY, state, obs_idx, obs_center, obs_half, u, 0.0, MC)
        u[d] = 1.0
        for j in range(n_out):
            u[d + 1 + j] = o_prev[j]
        total = 0.0
        t = 0
        while True:
            a, n_tie = act(W, u, net, out, ARGMAX, OUTPUT, script, n_script, rng, log, n_tie, t_trial, MC)
            r, done = env_step(FAMILY, state, a, params, 0.0, MC)
            total += r
            t += 1
            t_trial += 1
            rs = r / reward_scale
            env_observe(FAMILY, state, obs_idx, obs_center, obs_half, un, 0.0, MC)
            un[d] = 1.0
            for j in range(n_out):
                un[d + 1 + j] = out[j]
            presynaptic(u, out, d, PRE, pre)
            if RESET == RESET_STEP:
                y = 0.0
            y = rule_update(FORM, UPDATE, RECUR, RESET == RESET_SYNAPSE, ARGMAX, OUTPUT, PRE, W, Y, rows, cols, un, d, pre,
                            out, nxt, hist, sync_hist, rs, w, y, rule.modulated, rule.normalise, 0.0, MC)
            if done or t >= max_steps:
                break
            for k in range(n_in):
                u[k] = un[k]
        for j in range(n_out):
            o_prev[j] = out[j]
        returns[ep] = total
        steps[ep] = t
    for s in range(n_out * n_in):
        final[s] = W[s]
    n_log[0] = n_tie if n_tie <= max_log else -1


def population_kernel(spec: KernelSpec, math: str = DEFAULT_MATH):
    """The population kernel specialised to ``spec`` and ``math`` (compiled once per process, cached on disk).

    ``kernel(task, rule, W_rules, jobs, n_episodes, seed, out)`` runs job ``j`` of ``jobs`` (a :class:`JobList`): a
    trial of rule ``W_rules[jobs.row[j]]`` drawing from the stream ``stream_seed(seed, jobs.rule[j], jobs.trial[j])``
    (the rule's and the trial's numbers in the whole run), with the tie script ``jobs.scripts[j, :jobs.n_scripts[j]]``;
    it fills row ``j`` of ``out`` (a :class:`Jobs`): ``returns[j, e]``, ``steps[j, e]``, ``final[j]``, the tie log
    ``logs[j]`` and ``n_logs[j]``. A run split into chunks of
    jobs (threads, Ray tasks) gives the same numbers as one call. ``math`` (``evaluation.math``): ``libm`` calls
    the C library's tanh/sin/cos, ``portable`` the Cephes forms of :mod:`plasticrl.kernels.simd.generic`.
    """
    require(math in MATHS, "evaluation.math", f"must be one of {list(MATHS)}, got {math!r}")
    return _population_kernel(spec, PORTABLE if math == "portable" else LIBM)


@lru_cache(maxsize=None)
def _population_kernel(spec: KernelSpec, MC: int):
    FAMILY = spec.family  # an int, or an outside family's handle (numba specialises on its type)
    FORM, ARGMAX, PRE, RESET, OUTPUT, UPDATE = spec_switches(spec)
    if len(spec.shape) != 2:
        raise ValueError(f"the scalar kernel needs KernelSpec.shape = (observed variables, actions), got {spec.shape!r}")
    D, N_OUT = (int(v) for v in spec.shape)

    @njit(parallel=True, cache=True, error_model="numpy")
    def run_jobs(task, rule, W_rules, jobs, n_episodes, seed, out):
        if task.n_actions != N_OUT or task.obs_idx.shape[0] != D or rule.rows.shape[0] != N_OUT * (D + 1 + N_OUT):
            raise ValueError("the task's shape differs from the kernel's (KernelSpec.shape)")
        job_row, job_rule, job_trial, scripts, n_scripts = jobs
        returns, steps, final, logs, n_logs = out
        for j in prange(job_row.shape[0]):
            _trial(FAMILY, FORM, ARGMAX, PRE, RESET, OUTPUT, UPDATE, D, N_OUT, MC, task, rule, W_rules[job_row[j]], n_episodes,
                   stream_seed(seed, job_rule[j], job_trial[j]), scripts[j], n_scripts[j], returns[j], steps[j], final[j],
                   logs[j], n_logs[j:j + 1])

    return run_jobs


class Rollout(NamedTuple):
    """What :meth:`Simulator.run` returns, per rule ``i``, trial ``k`` and episode ``e``."""

    returns: np.ndarray  # float64 [P, T, E]: sum of raw rewards
    steps: np.ndarray  # int64 [P, T, E]
    final_weights: np.ndarray  # float64 [P, T, n_out, n_in]: policy weights at the end of the trial
    branches: np.ndarray | None = None  # int64 [P]: distinct tie-break branches among each rule's trials (memo)
    simulated: int = 0  # trials actually simulated (the rest were copies of identical branches)


class JobList(NamedTuple):
    """The jobs a kernel call runs, one row each (int64): which rule row, its number, its trial, its tie script."""

    row: np.ndarray  # [J]: the row of W_rules
    rule: np.ndarray  # [J]: the rule's number in the whole run (its random stream)
    trial: np.ndarray  # [J]: the trial's number
    scripts: np.ndarray  # [J, S]: tie choices to replay
    n_scripts: np.ndarray  # [J]: how many of them


class Jobs(NamedTuple):
    """The outputs of :meth:`Simulator.run_jobs`, one row per job (a kernel fills them in place)."""

    returns: np.ndarray  # float64 [J, E]
    steps: np.ndarray  # int64 [J, E]
    final: np.ndarray  # float64 [J, S]
    logs: np.ndarray  # int64 [J, max_ties, 3]: (step of the trial, outputs tied, choice) of each tie
    n_logs: np.ndarray  # int64 [J]: ties met, -1 when more than max_ties


def job_list(row, rule, trial, scripts=None, n_scripts=None) -> JobList:
    """The :class:`JobList` of these rows (int64, contiguous); no tie scripts unless given."""
    as_i64 = lambda a: np.ascontiguousarray(np.asarray(a, dtype=np.int64))  # noqa: E731
    J = len(row)
    if scripts is None:
        scripts, n_scripts = np.zeros((J, 1), dtype=np.int64), np.zeros(J, dtype=np.int64)
    return JobList(as_i64(row), as_i64(rule), as_i64(trial), as_i64(scripts), as_i64(n_scripts))


def new_outputs(n_jobs: int, n_episodes: int, n_synapses: int, max_ties: int) -> Jobs:
    """Zeroed outputs for ``n_jobs`` jobs (what a kernel call fills)."""
    J, E = int(n_jobs), int(n_episodes)
    return Jobs(np.zeros((J, E)), np.zeros((J, E), dtype=np.int64), np.zeros((J, n_synapses)),
                np.zeros((J, max_ties, 3), dtype=np.int64), np.zeros(J, dtype=np.int64))


class Simulator:
    """Runs rules on a task: the Python face of the population kernel (arrays in, arrays out).

    ``memo`` (``evaluation.memo``, default on): a trial whose random stream chooses alike at every
    tie of an already simulated trial of the same rule is identical to it, step for step, and is
    copied instead of simulated (:mod:`plasticrl.engine.branches`); the numbers are the same either way.
    ``max_ties``: the ties a trial's log keeps (a trial with more is always simulated).
    ``kernel`` (``evaluation.kernel``): ``lanes`` (default: trials side by side in SIMD lanes,
    :mod:`plasticrl.engine.lanes`, byte-identical to ``scalar``; a wave of fewer jobs than lanes runs on the scalar
    kernel), ``scalar`` (one trial per thread at a time), or ``lanes_fast`` (vectorised tanh/cos/sin
    approximations: deterministic, not identical). Both rule updates (ordered and synchronous) run on every kernel.
    """

    def __init__(self, task: Task, rule: RuleSettings = RuleSettings(), memo: bool = True, max_ties: int = 64,
                 kernel: str = DEFAULT_KERNEL, math: str = DEFAULT_MATH):
        require(kernel in KERNELS, "evaluation.kernel", f"must be one of {list(KERNELS)}, got {kernel!r}")
        require(math in MATHS, "evaluation.math", f"must be one of {list(MATHS)}, got {math!r}")
        if rule.form == 4 and rule.output == "tanh":  # a legal but degenerate run: said when it runs, not at the check
            warnings.warn(ABCD_TANH_WARNING, UserWarning, stacklevel=2)
        self.task = task
        self.rule = rule
        self.memo = bool(memo)
        self.kernel = kernel
        self.math = math
        self.max_ties = int(max_ties)
        order = synapse_order(task.obs_dim, task.n_actions, rule.order_major, rule.bias_position)
        n_in = task.obs_dim + 1 + task.n_actions
        self.rows = order // n_in
        self.cols = order % n_in
        self.n_synapses = int(order.shape[0])
        self.n_weights = rule.size(self.n_synapses)  # the genome's length (ABCD per synapse: 5 per synapse)
        self.spec = KernelSpec.of(task, rule)
        self.task_params = task.params
        self.rule_params = RuleParams(self.rows, self.cols, int(rule.window), float(rule.init_weight),
                                      bool(rule.reset_policy_state), rule.modulation == "reward", rule.normalise == "max_abs")

    def _weights(self, weights) -> np.ndarray:
        W = np.ascontiguousarray(np.atleast_2d(np.asarray(weights, dtype=np.float64)))
        require(W.shape[1] == self.n_weights, "agent.weights",
                f"a rule of form {self.rule.form} (window {self.rule.window}) has {self.n_weights} weights on {self.task.name}, got {W.shape[1]}")
        require(bool(np.all(np.isfinite(W))), "agent.weights", "must be finite numbers")
        return W

    def run_jobs(self, W: np.ndarray, job_row, job_rule, job_trial, n_episodes: int, seed: int, scripts=None,
                 n_scripts=None) -> Jobs:
        """Simulate job ``j``: trial ``job_trial[j]`` of rule ``W[job_row[j]]`` numbered ``job_rule[j]``,
        with an optional tie script (``scripts[j, :n_scripts[j]]``); one parallel kernel call."""
        J = len(job_row)
        out = new_outputs(J, n_episodes, self.n_synapses, self.max_ties)
        if J:
            jobs = job_list(job_row, job_rule, job_trial, scripts, n_scripts)
            self._kernel(J)(self.task_params, self.rule_params, W, jobs, int(n_episodes), np.uint64(int(seed) % 2**64), out)
        return out

    def _kernel(self, n_jobs: int):
        """The kernel for a wave of ``n_jobs``: ``lanes`` runs a wave with fewer jobs than lanes on the scalar
        kernel (byte-identical, and faster than lanes left masked); ``lanes_fast`` always runs on lanes. Under
        ``math=portable`` the lanes take the portable forms on the whole vector (lanes_fast's numbers)."""
        from plasticrl.engine.lanes import LANES, lanes_kernel

        if self.kernel == "scalar" or (self.kernel == "lanes" and n_jobs < LANES):
            return population_kernel(self.spec, self.math)
        return lanes_kernel(self.spec, LANES, fast=self.kernel == "lanes_fast" or self.math == "portable")

    def run(self, weights: np.ndarray, n_trials: int, n_episodes: int, seed: int, first_trial: int = 0,
            first_rule: int = 0, memo: bool | None = None) -> Rollout:
        """Run ``n_trials`` trials of ``n_episodes`` for each rule of ``weights[P, n_w]``.

        Rules are numbered from ``first_rule`` and trials from ``first_trial``; their random streams
        follow the numbers. ``memo`` (default: the simulator's) copies trials that repeat a branch.
        """
        W = self._weights(weights)
        require(int(n_trials) >= 1, "evaluation.trials", f"must be an integer >= 1, got {n_trials}")
        require(int(n_episodes) >= 1, "evaluation.episodes", f"must be an integer >= 1, got {n_episodes}")
        P, T = W.shape[0], int(n_trials)
        use_memo = self.memo if memo is None else bool(memo)
        if use_memo:
            plan = memo_plan(self.run_jobs, self.max_ties, W, T, int(n_episodes), seed, int(first_trial), int(first_rule))
        else:
            rows = np.repeat(np.arange(P), T)
            jobs = self.run_jobs(W, rows, rows + int(first_rule), np.tile(np.arange(T), P) + int(first_trial), int(n_episodes), seed)
            source = np.arange(P * T).reshape(P, T)
            plan = (jobs, source, np.array([distinct_branches(jobs, source[i]) for i in range(P)], dtype=np.int64), P * T)
        jobs, source, branches, simulated = plan
        t = self.task
        idx = source.reshape(-1)
        return Rollout(jobs.returns[idx].reshape(P, T, -1), jobs.steps[idx].reshape(P, T, -1),
                       jobs.final[idx].reshape(P, T, t.n_actions, t.obs_dim + 1 + t.n_actions), branches, simulated)
