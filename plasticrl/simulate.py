"""The online RL trial (Sections 2 and 3.4) as numba kernels, and a population entry point.

A *trial* is a run of ``n_episodes`` episodes on one policy whose weights start at ``init_weight``
(1.0) and carry over from episode to episode; every step the rule updates every synapse. The only
randomness is the argmax tie-break, drawn from the trial's own SplitMix64 stream seeded by
``stream_seed(seed, individual, trial)``, so results are identical whatever the number of threads.

Step ``t`` of an episode: observe ``s_t``; ``net, o_t = policy(W, [obs_t, 1, o_{t-1}])``; act
``a_t = argmax``; the environment returns ``r_{t+1}, s_{t+1}``; for Eq. 1/2 the policy is run once more
on ``[obs_{t+1}, 1, o_t]`` with the unmodified weights; then the rule sweeps all synapses with
``r_{t+1} / reward_scale``. The episode ends at a terminal state or after ``max_steps`` steps.

Kernels take two flat read-only tuples, :class:`~plasticrl.envs.core.TaskParams` and
:class:`RuleParams`, and write plain output arrays. The switches that are fixed for a whole run (task
family, rule form, argmax, pre-synaptic reading, state reset, output layer: :class:`KernelSpec`) are
compile-time constants: :func:`population_kernel` builds (and numba caches) one kernel per combination,
so no step tests them.
"""

from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from .envs import Task
from .envs.core import MAX_STATE, env_reset, env_step, observe
from .errors import require
from .policy import ARGMAX_NAMES, ARGMAX_NET, OUTPUT_NAMES, argmax_tiebreak, output_activation, policy_forward, synapse_order
from .rng import stream_seed
from .rule import (
    PRE_NAMES,
    RESET_EPISODE,
    RESET_NAMES,
    RESET_STEP,
    RESET_SYNAPSE,
    RuleSettings,
    lookahead,
    presynaptic,
    push_history,
    sweep_eq1,
    sweep_eq2,
    sweep_eq3,
)

__all__ = ["KernelSpec", "RuleParams", "Rollout", "RuleSettings", "Simulator", "population_kernel"]


class RuleParams(NamedTuple):
    """What a trial kernel reads of the rule settings (besides the compile-time :class:`KernelSpec`)."""

    rows: np.ndarray  # int64 [S]: output neuron of the s-th synapse in the rule's order
    cols: np.ndarray  # int64 [S]: input column of the s-th synapse
    window: int  # Eq. 1's history length (1 for the other forms)
    init_weight: float
    reset_policy_state: bool  # o_{t-1} := 0 at each episode start


class KernelSpec(NamedTuple):
    """The switches fixed for a run; each combination is its own compiled kernel."""

    family: int
    form: int
    argmax: int
    pre_mode: int
    rule_reset: int
    output: int

    @classmethod
    def of(cls, task: Task, rule: RuleSettings) -> "KernelSpec":
        return cls(int(task.family_id), int(rule.form), ARGMAX_NAMES[rule.argmax], PRE_NAMES[rule.recurrent_pre],
                   RESET_NAMES[rule.state_reset], OUTPUT_NAMES[rule.output])


@njit(inline="always", error_model="numpy")
def _trial(FAMILY, FORM, ARGMAX, PRE, RESET, OUTPUT, task, rule, w, n_episodes, seed, returns, steps, final):
    """One RL trial; writes ``returns[e]``, ``steps[e]`` per episode and the final policy weights ``final``.

    Inlined into each specialised population kernel, where the upper-case switches are constants.
    """
    n_out = task.n_actions
    obs_idx, obs_center, obs_half = task.obs_idx, task.obs_center, task.obs_half
    rows, cols = rule.rows, rule.cols
    d = obs_idx.shape[0]
    n_in = d + 1 + n_out
    n_syn = rows.shape[0]
    W = np.full((n_out, n_in), rule.init_weight)
    Wf = W.reshape(n_out * n_in)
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
    Hpre = np.zeros((n_syn, m))
    Hpost = np.zeros((n_syn, m))
    Htheta = np.zeros((n_syn, m))
    Hr = np.zeros(m)
    rng = np.empty(1, dtype=np.uint64)
    rng[0] = seed
    levels = task.levels
    n_levels = levels.shape[0]
    block, max_steps, reward_scale = task.block, task.max_steps, task.reward_scale
    y = 0.0
    for ep in range(n_episodes):
        params = levels[(ep // block) % n_levels]
        env_reset(FAMILY, state, params)
        if rule.reset_policy_state:
            o_prev[:] = 0.0
        if RESET == RESET_EPISODE:
            y = 0.0
        if FORM == 1:
            Hpre[:] = 0.0
            Hpost[:] = 0.0
            Htheta[:] = 0.0
            Hr[:] = 0.0
        observe(state, obs_idx, obs_center, obs_half, u)
        u[d] = 1.0
        for j in range(n_out):
            u[d + 1 + j] = o_prev[j]
        total = 0.0
        t = 0
        while True:
            policy_forward(W, u, net, out)
            a = argmax_tiebreak(net if ARGMAX == ARGMAX_NET else out, rng)
            output_activation(out, a, OUTPUT)
            r, done = env_step(FAMILY, state, a, params)
            total += r
            t += 1
            rs = r / reward_scale
            observe(state, obs_idx, obs_center, obs_half, un)
            un[d] = 1.0
            for j in range(n_out):
                un[d + 1 + j] = out[j]
            presynaptic(u, out, d, PRE, pre)
            if RESET == RESET_STEP:
                y = 0.0
            if FORM == 3:
                y = sweep_eq3(Wf, rows, cols, pre, out, rs, w, y, RESET == RESET_SYNAPSE)
            else:
                lookahead(W, un, d, ARGMAX, OUTPUT, PRE, net_n, out_n, pre_n)
                if FORM == 2:
                    y = sweep_eq2(Wf, rows, cols, pre_n, out_n, pre, out, rs, w, y, RESET == RESET_SYNAPSE)
                else:
                    push_history(Hpre, Hpost, Htheta, Hr, rows, cols, pre, out, Wf, rs)
                    y = sweep_eq1(Wf, rows, cols, pre_n, out_n, Hpre, Hpost, Htheta, Hr, w, y, RESET == RESET_SYNAPSE)
            if done or t >= max_steps:
                break
            for k in range(n_in):
                u[k] = un[k]
        for j in range(n_out):
            o_prev[j] = out[j]
        returns[ep] = total
        steps[ep] = t
    for s in range(n_out * n_in):
        final[s] = Wf[s]


@lru_cache(maxsize=None)
def population_kernel(spec: KernelSpec):
    """The population kernel specialised to ``spec`` (compiled once per process, cached on disk).

    ``kernel(task, rule, W_rules, first_rule, first_trial, n_trials, n_episodes, seed, returns, steps,
    final)`` runs trials ``first_trial .. first_trial + n_trials - 1`` of each rule ``W_rules[i]`` and
    fills ``returns[i, k, e]``, ``steps[i, k, e]`` and ``final[i, k]``. Trial ``first_trial + k`` of rule
    ``first_rule + i`` draws from ``stream_seed(seed, first_rule + i, first_trial + k)``, so a run split
    into chunks of rules or of trials (threads, Ray tasks) gives the same numbers as one call.
    """
    FAMILY, FORM, ARGMAX, PRE, RESET, OUTPUT = (int(v) for v in spec)

    @njit(parallel=True, cache=True, error_model="numpy")
    def run_population(task, rule, W_rules, first_rule, first_trial, n_trials, n_episodes, seed, returns, steps, final):
        n_rules = W_rules.shape[0]
        for job in prange(n_rules * n_trials):
            i = job // n_trials
            k = job % n_trials
            _trial(FAMILY, FORM, ARGMAX, PRE, RESET, OUTPUT, task, rule, W_rules[i], n_episodes,
                   stream_seed(seed, first_rule + i, first_trial + k), returns[i, k], steps[i, k], final[i, k])

    return run_population


class Rollout(NamedTuple):
    """What :meth:`Simulator.run` returns, per rule ``i``, trial ``k`` and episode ``e``."""

    returns: np.ndarray  # float64 [P, T, E]: sum of raw rewards
    steps: np.ndarray  # int64 [P, T, E]
    final_weights: np.ndarray  # float64 [P, T, n_out, n_in]: policy weights at the end of the trial


class Simulator:
    """Runs rules on a task: the Python face of the population kernel (arrays in, arrays out)."""

    def __init__(self, task: Task, rule: RuleSettings = RuleSettings()):
        self.task = task
        self.rule = rule
        order = synapse_order(task.obs_dim, task.n_actions, rule.order_major, rule.bias_position)
        n_in = task.obs_dim + 1 + task.n_actions
        self.rows = order // n_in
        self.cols = order % n_in
        self.n_synapses = int(order.shape[0])
        self.spec = KernelSpec.of(task, rule)
        self.task_params = task.params
        self.rule_params = RuleParams(self.rows, self.cols, int(rule.window), float(rule.init_weight),
                                      bool(rule.reset_policy_state))

    def run(self, weights: np.ndarray, n_trials: int, n_episodes: int, seed: int, first_trial: int = 0,
            first_rule: int = 0) -> Rollout:
        """Run ``n_trials`` trials of ``n_episodes`` for each rule of ``weights[P, n_w]``.

        Rules are numbered from ``first_rule`` and trials from ``first_trial``; their random streams
        follow the numbers.
        """
        W = np.ascontiguousarray(np.atleast_2d(np.asarray(weights, dtype=np.float64)))
        require(W.shape[1] == self.rule.n_weights, "agent.weights",
                f"a rule of form {self.rule.form} (window {self.rule.window}) has {self.rule.n_weights} weights, got {W.shape[1]}")
        require(bool(np.all(np.isfinite(W))), "agent.weights", "must be finite numbers")
        require(int(n_trials) >= 1, "evaluation.trials", f"must be an integer >= 1, got {n_trials}")
        require(int(n_episodes) >= 1, "evaluation.episodes", f"must be an integer >= 1, got {n_episodes}")
        P = W.shape[0]
        returns = np.zeros((P, n_trials, n_episodes))
        steps = np.zeros((P, n_trials, n_episodes), dtype=np.int64)
        final = np.zeros((P, n_trials, self.n_synapses))
        population_kernel(self.spec)(
            self.task_params, self.rule_params, W, int(first_rule), int(first_trial), int(n_trials), int(n_episodes),
            np.uint64(int(seed) % 2**64), returns, steps, final,
        )
        t = self.task
        return Rollout(returns, steps, final.reshape(P, n_trials, t.n_actions, t.obs_dim + 1 + t.n_actions))
