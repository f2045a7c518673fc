"""The online RL trial (Sections 2 and 3.4) as numba kernels, and a population entry point.

A *trial* is a run of ``n_episodes`` episodes on one policy whose weights start at ``init_weight``
(1.0) and carry over from episode to episode; every step the rule updates every synapse. The only
randomness is the argmax tie-break, drawn from the trial's own SplitMix64 stream seeded by
``stream_seed(seed, individual, trial)``, so results are identical whatever the number of threads.

Step ``t`` of an episode: observe ``s_t``; ``net, o_t = policy(W, [obs_t, 1, o_{t-1}])``; act
``a_t = argmax``; the environment returns ``r_{t+1}, s_{t+1}``; for Eq. 1/2 the policy is run once more
on ``[obs_{t+1}, 1, o_t]`` with the unmodified weights; then the rule sweeps all synapses with
``r_{t+1} / reward_scale``. The episode ends at a terminal state or after ``max_steps`` steps.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from .envs import Task
from .envs.core import MAX_STATE, env_reset, env_step, observe
from .errors import require
from .nets import (
    ARGMAX_ACTIVATION,
    ARGMAX_NET,
    OUTPUT_NAMES,
    RESET_EPISODE,
    RESET_NAMES,
    RESET_STEP,
    RESET_SYNAPSE,
    first_argmax,
    output_activation,
    policy_forward,
    rule_size,
    select_action,
    sweep_eq1,
    sweep_eq2,
    sweep_eq3,
    synapse_order,
)
from .rng import stream_seed


@njit(cache=True, error_model="numpy")
def run_trial(
    family, levels, block, max_steps, obs_idx, obs_center, obs_half, n_out,
    w, form, window, rows, cols, argmax_mode, pre_mode, rule_reset, reset_policy_state, output_mode,
    reward_scale, init_weight, n_episodes, seed, returns, steps, final,
):
    """One RL trial; writes ``returns[e]``, ``steps[e]`` per episode and the final policy weights ``final``."""
    d = obs_idx.shape[0]
    n_in = d + 1 + n_out
    n_syn = rows.shape[0]
    W = np.full((n_out, n_in), init_weight)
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
    m = window if form == 1 else 1
    Hpre = np.zeros((n_syn, m))
    Hpost = np.zeros((n_syn, m))
    Htheta = np.zeros((n_syn, m))
    Hr = np.zeros(m)
    rng = np.empty(1, dtype=np.uint64)
    rng[0] = seed
    n_levels = levels.shape[0]
    y = 0.0
    reset_each = rule_reset == RESET_SYNAPSE
    for ep in range(n_episodes):
        params = levels[(ep // block) % n_levels]
        env_reset(family, state, params)
        if reset_policy_state:
            o_prev[:] = 0.0
        if rule_reset == RESET_EPISODE:
            y = 0.0
        if form == 1:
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
            a = select_action(net, out, argmax_mode, rng)
            output_activation(out, a, output_mode)
            r, done = env_step(family, state, a, params)
            total += r
            t += 1
            rs = r / reward_scale
            observe(state, obs_idx, obs_center, obs_half, un)
            un[d] = 1.0
            for j in range(n_out):
                un[d + 1 + j] = out[j]
            for k in range(n_in):
                pre[k] = u[k]
            if pre_mode == 1:
                for j in range(n_out):
                    pre[d + 1 + j] = out[j]
            if rule_reset == RESET_STEP:
                y = 0.0
            if form == 3:
                y = sweep_eq3(Wf, rows, cols, pre, out, rs, w, y, reset_each)
            else:
                policy_forward(W, un, net_n, out_n)
                output_activation(out_n, first_argmax(net_n if argmax_mode == ARGMAX_NET else out_n), output_mode)
                for k in range(n_in):
                    pre_n[k] = un[k]
                if pre_mode == 1:
                    for j in range(n_out):
                        pre_n[d + 1 + j] = out_n[j]
                if form == 2:
                    y = sweep_eq2(Wf, rows, cols, pre_n, out_n, pre, out, rs, w, y, reset_each)
                else:
                    for s in range(n_syn):
                        for l in range(m - 1, 0, -1):
                            Hpre[s, l] = Hpre[s, l - 1]
                            Hpost[s, l] = Hpost[s, l - 1]
                            Htheta[s, l] = Htheta[s, l - 1]
                        Hpre[s, 0] = pre[cols[s]]
                        Hpost[s, 0] = out[rows[s]]
                        Htheta[s, 0] = Wf[rows[s] * n_in + cols[s]]
                    for l in range(m - 1, 0, -1):
                        Hr[l] = Hr[l - 1]
                    Hr[0] = rs
                    y = sweep_eq1(Wf, rows, cols, pre_n, out_n, Hpre, Hpost, Htheta, Hr, w, y, reset_each)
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


@njit(parallel=True, cache=True, error_model="numpy")
def run_population(
    family, levels, block, max_steps, obs_idx, obs_center, obs_half, n_out,
    W_rules, form, window, rows, cols, argmax_mode, pre_mode, rule_reset, reset_policy_state, output_mode,
    reward_scale, init_weight, first_rule, first_trial, n_trials, n_episodes, seed, returns, steps, final,
):
    """Trials ``first_trial .. first_trial + n_trials - 1`` of each rule ``W_rules[i]``.

    Fills ``returns[i, k, e]``, ``steps[i, k, e]`` and the final policy weights ``final[i, k]``. Trial
    ``first_trial + k`` of rule ``first_rule + i`` draws from the stream
    ``stream_seed(seed, first_rule + i, first_trial + k)``, so a run split into chunks of rules or of
    trials (threads, Ray tasks) gives the same numbers as one call.
    """
    n_rules = W_rules.shape[0]
    for job in prange(n_rules * n_trials):
        i = job // n_trials
        k = job % n_trials
        run_trial(
            family, levels, block, max_steps, obs_idx, obs_center, obs_half, n_out,
            W_rules[i], form, window, rows, cols, argmax_mode, pre_mode, rule_reset, reset_policy_state, output_mode,
            reward_scale, init_weight, n_episodes, stream_seed(seed, first_rule + i, first_trial + k), returns[i, k], steps[i, k], final[i, k],
        )


class Rollout(NamedTuple):
    """What :meth:`Simulator.run` returns, per rule ``i``, trial ``k`` and episode ``e``."""

    returns: np.ndarray  # float64 [P, T, E]: sum of raw rewards
    steps: np.ndarray  # int64 [P, T, E]
    final_weights: np.ndarray  # float64 [P, T, n_out, n_in]: policy weights at the end of the trial


@dataclass(frozen=True)
class RuleSettings:
    """The rule form and the unstated readings, as chosen in ``conf/rule`` and ``conf/policy``."""

    form: int = 3
    window: int = 1
    state_reset: str = "step"  # synapse | step | episode | trial
    recurrent_pre: str = "input"  # input (o_{t-1}) | current (o_t)
    argmax: str = "net"  # net | activation
    order_major: str = "output"  # output | input
    bias_position: str = "last"  # last | first
    reset_policy_state: bool = True  # o_{t-1} := 0 at each episode start
    output: str = "tanh"  # tanh | winner | onehot: the output layer's activation after the action is chosen
    init_weight: float = 1.0

    def __post_init__(self):
        require(self.form in (1, 2, 3), "rule.form", f"must be 1, 2 or 3 (Eq. 1/2/3), got {self.form!r}")
        require(isinstance(self.window, int) and not isinstance(self.window, bool) and self.window >= 1, "rule.window", f"must be an integer >= 1, got {self.window!r}")
        require(self.state_reset in RESET_NAMES, "rule.state_reset", f"must be one of {list(RESET_NAMES)}, got {self.state_reset!r}")
        require(self.recurrent_pre in ("input", "current"), "rule.recurrent_pre", f"must be 'input' or 'current', got {self.recurrent_pre!r}")
        require(self.argmax in ("net", "activation"), "policy.argmax", f"must be 'net' or 'activation', got {self.argmax!r}")
        require(self.order_major in ("output", "input"), "policy.order", f"must be 'output' or 'input', got {self.order_major!r}")
        require(self.bias_position in ("last", "first"), "policy.bias_position", f"must be 'last' or 'first', got {self.bias_position!r}")
        require(self.output in OUTPUT_NAMES, "policy.output", f"must be one of {list(OUTPUT_NAMES)}, got {self.output!r}")

    @property
    def n_weights(self) -> int:
        return rule_size(self.form, self.window)


class Simulator:
    """Runs rules on a task: the Python face of :func:`run_population` (arrays in, arrays out)."""

    def __init__(self, task: Task, rule: RuleSettings = RuleSettings()):
        self.task = task
        self.rule = rule
        order = synapse_order(task.obs_dim, task.n_actions, rule.order_major, rule.bias_position)
        n_in = task.obs_dim + 1 + task.n_actions
        self.rows = order // n_in
        self.cols = order % n_in
        self.n_synapses = int(order.shape[0])

    def run(self, weights: np.ndarray, n_trials: int, n_episodes: int, seed: int, first_trial: int = 0,
            first_rule: int = 0):
        """Run ``n_trials`` trials of ``n_episodes`` for each rule of ``weights[P, n_w]``.

        Returns a :class:`Rollout`. Rules are numbered from ``first_rule`` and trials from
        ``first_trial``; their random streams follow the numbers.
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
        t, r = self.task, self.rule
        run_population(
            t.family_id, t.levels, t.block, t.max_steps, t.obs_idx, t.obs_center, t.obs_half, t.n_actions,
            W, r.form, r.window, self.rows, self.cols,
            ARGMAX_NET if r.argmax == "net" else ARGMAX_ACTIVATION,
            1 if r.recurrent_pre == "current" else 0,
            RESET_NAMES[r.state_reset], bool(r.reset_policy_state), OUTPUT_NAMES[r.output],
            t.reward_scale, r.init_weight, int(first_rule), int(first_trial), int(n_trials), int(n_episodes), np.uint64(int(seed) % 2**64), returns, steps, final,
        )
        n_in = t.obs_dim + 1 + t.n_actions
        return Rollout(returns, steps, final.reshape(P, n_trials, t.n_actions, n_in))
