"""The plastic policy and its rule one step at a time: the agent-step kernel (:class:`~plasticrl.gym.plastic_agent.PlasticAgent`
and ``task=gym`` call it).

:mod:`plasticrl.engine.simulate` runs a whole trial inside one kernel, its environment compiled in. Here the
environment is someone else's (a gymnasium env, stepped in Python), so the trial loop is cut at the
environment: one call of :func:`agent_kernel`'s kernel advances *every* live trial of a batch by one step
(learn from the transition just seen, then choose the next action), and the caller steps the envs.

Every equation is the fused kernel's own function, called, never copied: the observation scaling
(:func:`plasticrl.kernels.envs.core.observe`), the forward pass, argmax, tie-break and output layer
(:mod:`plasticrl.kernels.policy`), the pre-synaptic reading and the rule's sweeps, ordered or synchronous, with
Eq. 1/2's look-ahead (:func:`plasticrl.kernels.rule.rule_update`). What is written here is only the order in
which :func:`plasticrl.engine.simulate._trial` calls them, cut in two at ``env_step``:

* *begin* (an episode's first step, obs ``s_0``): ``o_{t-1} := 0`` (``policy.reset_state``), the rule's
  state reset under ``rule.state_reset=episode``, Eq. 1's histories zeroed, ``u = [obs(s_0), 1, o_{t-1}]``;
* *act*: ``net, o_t = policy(W, u)``; ``a_t = argmax`` (the ``q``-th tie of the trial: ``script[q]`` or a
  draw from the trial's stream, logged); the output layer replaces ``o_t``;
* *learn* (the env returned ``r_{t+1}, s_{t+1}``): ``un = [obs(s_{t+1}), 1, o_t]``; pre; the rule sweeps
  every synapse with ``r_{t+1} / reward_scale``; unless the episode ended there, ``u := un``;
* *end*: the episode ended: ``o_{t-1} := o_t`` (carried to the next episode unless reset).

So a trial stepped here draws the same ties in the same order and makes the same floating-point
operations as the fused kernel: on our own envs the returns, steps, final weights and tie logs are
byte-identical (tests/test_gym_task.py).
"""

from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from plasticrl.kernels.envs.core import observe
from plasticrl.errors import require
from plasticrl.kernels.policy import ARGMAX_NAMES, OUTPUT_NAMES, act
from plasticrl.kernels.rule import (PRE_NAMES, RESET_EPISODE, RESET_NAMES, RESET_STEP, RESET_SYNAPSE, UPDATE_NAMES, RuleSettings,
                   presynaptic, rule_update)

__all__ = ["AgentState", "SCALES", "agent_kernel", "check_spaces", "new_state", "obs_scaling"]


class AgentState(NamedTuple):
    """Every per-trial quantity of a batch of ``J`` trials, one row per trial (the fused kernel's locals)."""

    W: np.ndarray  # float64 [J, n_out * n_in]: the policy weights, flat (W[j * n_in + k])
    u: np.ndarray  # [J, n_in]: [obs_t, 1, o_{t-1}]
    un: np.ndarray  # [J, n_in]: [obs_{t+1}, 1, o_t]
    pre: np.ndarray  # [J, n_in]
    pre_n: np.ndarray  # [J, n_in]
    net: np.ndarray  # [J, n_out]
    out: np.ndarray  # [J, n_out]
    net_n: np.ndarray  # [J, n_out]
    out_n: np.ndarray  # [J, n_out]
    o_prev: np.ndarray  # [J, n_out]
    Hpre: np.ndarray  # [J, n_syn * m] Eq. 1 histories (async), else [J, 0]
    Hpost: np.ndarray
    Htheta: np.ndarray
    Hr: np.ndarray  # [J, m]
    Y: np.ndarray  # [J, n_syn] sync: each synapse's rule state, else [J, 0]
    Gpre: np.ndarray  # sync Eq. 1 histories, else [J, 0]
    Gpost: np.ndarray
    Gtheta: np.ndarray
    X: np.ndarray
    y: np.ndarray  # float64 [J]: the ordered rule's recurrent state
    rng: np.ndarray  # uint64 [J, 1]: each trial's tie-break stream
    n_tie: np.ndarray  # int64 [J]: ties met so far
    t_trial: np.ndarray  # int64 [J]: actions taken so far in the trial


def new_state(J: int, obs_dim: int, n_out: int, rule: RuleSettings, streams) -> AgentState:
    """A fresh batch: weights at ``rule.init_weight``, every state zero, trial ``j`` drawing from stream
    ``streams[j]`` (:func:`plasticrl.kernels.rng.stream_seed` of its seed, rule and trial)."""
    n_in = obs_dim + 1 + n_out
    n_syn = n_out * n_in
    m = rule.window if rule.form == 1 else 1
    sync = rule.update != "async"
    z = lambda *shape: np.zeros((J,) + shape)  # noqa: E731
    return AgentState(
        np.full((J, n_syn), float(rule.init_weight)), z(n_in), z(n_in), z(n_in), z(n_in), z(n_out), z(n_out), z(n_out),
        z(n_out), z(n_out), z(n_syn * m if rule.form == 1 and not sync else 0), z(n_syn * m if rule.form == 1 and not sync else 0),
        z(n_syn * m if rule.form == 1 and not sync else 0), z(m), z(n_syn if sync else 0),
        z(m * n_in if sync and rule.form == 1 else 0), z(m * n_out if sync and rule.form == 1 else 0),
        z(m * n_syn if sync and rule.form == 1 else 0), z(n_in if sync and rule.form == 1 else 0), np.zeros(J),
        np.asarray(streams, dtype=np.uint64).reshape(J, 1).copy(), np.zeros(J, dtype=np.int64), np.zeros(J, dtype=np.int64),
    )


@lru_cache(maxsize=None)
def agent_kernel(form: int, argmax: int, pre_mode: int, rule_reset: int, output: int, update: int, modulated: bool = False,
                 normalise: bool = False):
    """The agent-step kernel for one combination of the run's switches (compile-time constants, as the fused
    kernel's :class:`~plasticrl.engine.simulate.KernelSpec`; compiled once, cached on disk).

    ``kernel(rows, cols, init_reset_policy, obs_idx, obs_center, obs_half, reward_scale, W_rules, job_row, S,
    live, obs, reward, learn, ended, begin, obs_start, scripts, n_scripts, logs, actions)`` advances each trial
    ``j = live[q]``: with ``learn[j]``, the rule learns from the transition to ``obs[j]`` paying ``reward[j]``;
    ``ended[j]``: the episode ended there (learnt from or not: ``task.learn_on_truncation``); with ``begin[j]``, a new episode starts from ``obs_start[j]``; then, unless the trial
    ended an episode and starts none, it acts: ``actions[j]``. Observations are the env's raw vectors; the
    kernel selects ``obs_idx`` and scales them (``(o - center) / half``) as the fused kernel's ``observe``.
    """
    FORM, ARGMAX, PRE, RESET, OUTPUT, UPDATE = form, argmax, pre_mode, rule_reset, output, update
    MOD, NORM = bool(modulated), bool(normalise)  # the ABCD forms' reward modulation; W / max|W| after each update
    RECUR = RESET != RESET_SYNAPSE and RESET != RESET_STEP
    EACH = RESET == RESET_SYNAPSE

    @njit(cache=True, error_model="numpy")
    def step_all(rows, cols, reset_policy, obs_idx, obs_center, obs_half, reward_scale, W_rules, job_row, S, live, obs,
                 reward, learn, ended, begin, obs_start, scripts, n_scripts, logs, actions):
        d = obs_idx.shape[0]
        n_out = S.out.shape[1]
        n_in = d + 1 + n_out
        for q in range(live.shape[0]):
            j = live[q]
            W, u, un, pre, pre_n = S.W[j], S.u[j], S.un[j], S.pre[j], S.pre_n[j]
            net, out, net_n, out_n, o_prev = S.net[j], S.out[j], S.net_n[j], S.out_n[j], S.o_prev[j]
            if learn[j]:
                rs = reward[j] / reward_scale
                observe(obs[j], obs_idx, obs_center, obs_half, un)
                un[d] = 1.0
                for k in range(n_out):
                    un[d + 1 + k] = out[k]
                presynaptic(u, out, d, PRE, pre)
                y = S.y[j]
                if RESET == RESET_STEP:
                    y = 0.0
                S.y[j] = rule_update(FORM, UPDATE, RECUR, EACH, ARGMAX, OUTPUT, PRE, W, S.Y[j], rows, cols, un, d, pre, out,
                                     (pre_n, net_n, out_n), (S.Hpre[j], S.Hpost[j], S.Htheta[j], S.Hr[j]),
                                     (S.Gpre[j], S.Gpost[j], S.Gtheta[j], S.X[j]), rs, W_rules[job_row[j]], y, MOD, NORM)
                if not ended[j]:
                    for k in range(n_in):
                        u[k] = un[k]
            if ended[j]:
                for k in range(n_out):
                    o_prev[k] = out[k]
            if begin[j]:
                if reset_policy:
                    o_prev[:] = 0.0
                if RESET == RESET_EPISODE:
                    S.y[j] = 0.0
                    S.Y[j][:] = 0.0
                if FORM == 1:
                    S.Gpre[j][:] = 0.0
                    S.Gpost[j][:] = 0.0
                    S.Gtheta[j][:] = 0.0
                    S.Hpre[j][:] = 0.0
                    S.Hpost[j][:] = 0.0
                    S.Htheta[j][:] = 0.0
                    S.Hr[j][:] = 0.0
                observe(obs_start[j], obs_idx, obs_center, obs_half, u)
                u[d] = 1.0
                for k in range(n_out):
                    u[d + 1 + k] = o_prev[k]
            elif ended[j]:
                actions[j] = -1  # the trial's last episode ended: no action
                continue
            a, n_tie = act(W, u, net, out, ARGMAX, OUTPUT, scripts[j], n_scripts[j], S.rng[j], logs[j], S.n_tie[j], S.t_trial[j])
            S.n_tie[j] = n_tie
            S.t_trial[j] += 1
            actions[j] = a

    return step_all


def kernel_for(rule: RuleSettings):
    """:func:`agent_kernel` for ``rule``'s switches (the names :class:`~plasticrl.engine.simulate.KernelSpec` reads)."""
    return agent_kernel(rule.form if rule.outside else int(rule.form), ARGMAX_NAMES[rule.argmax], PRE_NAMES[rule.recurrent_pre], RESET_NAMES[rule.state_reset],
                        OUTPUT_NAMES[rule.output], UPDATE_NAMES[rule.update], rule.modulation == "reward",
                        rule.normalise == "max_abs")


SCALES = ("bounds", "none")
UNIT_TOL = 1e-12  # bounds this close to [-1, 1] are [-1, 1] already (our own envs' are, up to an ulp)


def obs_scaling(space, observe=None, key: str = "task.observe", scale: str = "bounds", scale_key: str = "task.scale"):
    """``(obs_idx, center, half)`` of a ``Box`` observation space: component ``i`` is seen as
    ``(o_i - center_i) / half_i``, the fused kernel's ``observe``.

    ``scale="bounds"`` (default): a component whose bounds are both finite is mapped onto [-1, 1]
    (``center = (high + low) / 2``, ``half = (high - low) / 2``); one with an infinite bound, or whose bounds are
    [-1, 1] already (within ``UNIT_TOL``: our own envs' scaled observations, whose bounds are +-1 up to an ulp),
    is passed as it is (``center 0, half 1``: exact, where rescaling would move it by an ulp). ``"none"``: every
    component as it is. ``observe``: the observed components (default all), indices into the Box."""
    require(scale in SCALES, scale_key, f"must be one of {list(SCALES)}, got {scale!r}")
    low = np.asarray(space.low, dtype=np.float64).reshape(-1)
    high = np.asarray(space.high, dtype=np.float64).reshape(-1)
    n = low.shape[0]
    if observe is None:
        idx = np.arange(n, dtype=np.int64)
    else:
        vals = list(observe) if isinstance(observe, (list, tuple, np.ndarray)) else None
        require(vals is not None and len(vals) >= 1 and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in vals),
                key, f"must be a non-empty list of component indices in [0, {n}), got {observe!r}")
        bad = [int(v) for v in vals if not 0 <= int(v) < n]
        require(not bad, key, f"index {bad[0] if bad else ''} is out of range: the observation has {n} components, [0, {n})")
        require(len(set(int(v) for v in vals)) == len(vals), key, f"repeats a component: {list(vals)}")
        idx = np.asarray([int(v) for v in vals], dtype=np.int64)
    finite = np.isfinite(low) & np.isfinite(high) & (high > low)
    unit = (np.abs(low + 1.0) <= UNIT_TOL) & (np.abs(high - 1.0) <= UNIT_TOL)
    mapped = finite & ~unit & (scale == "bounds")
    lo, hi = np.where(mapped, low, -1.0), np.where(mapped, high, 1.0)
    center = np.where(mapped, (hi + lo) / 2.0, 0.0)
    half = np.where(mapped, (hi - lo) / 2.0, 1.0)
    return idx, np.ascontiguousarray(center), np.ascontiguousarray(half)


def check_spaces(observation_space, action_space, key: str = "observation_space", allow_box: bool = False):
    """``(obs_dim_full, n_actions, action_start, box)`` of a flat ``Box`` observation and a ``Discrete`` action space
    (``box`` False) or, with ``allow_box``, a flat ``Box`` action space with finite bounds (``box`` True, ``n_actions``
    its components, ``action_start`` 0); anything else is a :class:`~plasticrl.errors.ConfigError` naming ``key``."""
    from gymnasium import spaces

    require(isinstance(observation_space, spaces.Box), key,
            f"the observation space must be a Box (a vector of numbers), got {type(observation_space).__name__}: {observation_space}")
    require(len(observation_space.shape) == 1, key,
            f"the observation must be a flat vector, got a Box of shape {observation_space.shape} (an image? flatten it with a wrapper)")
    if allow_box and isinstance(action_space, spaces.Box):
        require(len(action_space.shape) == 1 and action_space.shape[0] >= 1, key,
                f"a Box action space must be a flat vector, got shape {action_space.shape}")
        low, high = np.asarray(action_space.low, dtype=np.float64), np.asarray(action_space.high, dtype=np.float64)
        require(bool(np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(high > low)), key,
                f"a Box action space needs finite bounds, low < high (each tanh output is mapped onto them), got {action_space}")
        return int(observation_space.shape[0]), int(action_space.shape[0]), 0, True
    allowed = "Discrete or a flat Box" if allow_box else "Discrete (the policy's argmax picks one of n actions)"
    require(isinstance(action_space, spaces.Discrete), key, f"the action space must be {allowed}, got {action_space}")
    n = int(action_space.n)
    require(n >= 2, key, f"the action space must have at least 2 actions, got {action_space}")
    return int(observation_space.shape[0]), n, int(action_space.start), False
