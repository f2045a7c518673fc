"""A plain-Python/numpy implementation of the online RL trial, written apart from the kernels.

It serves two purposes: the tests check the numba kernels against it (same equations, independent
code: vectorised policy, explicit histories, dictionaries of physics), and ``make bench`` times it
beside the kernels. It is slow by design of the language, not of the algorithm: no per-step shortcut
is taken that the kernel does not also take.
"""

import math

import numpy as np

from plasticrl.kernels.envs import Task, acrobot as _ac, cart_pole as _cp, mountain_car as _mc
from plasticrl.kernels.rng import randint as _randint_kernel, stream_seed
from plasticrl.engine.simulate import RuleSettings


def _named(module, row):
    return dict(zip(module.PARAM_NAMES, (float(v) for v in row)))


def mc_step(s, a, p):
    x, v = s[0], s[1]
    v = v + (2 * a / (p["n_actions"] - 1) - 1) * p["force"] - p["gravity"] * math.cos(3 * x)
    v = min(max(v, -p["max_speed"]), p["max_speed"])
    x = min(max(x + v, p["min_position"]), p["max_position"])
    if x == p["min_position"] and v < 0:
        v = 0.0
    s[0], s[1] = x, v
    goal = x >= p["goal_position"] if p["goal_inclusive"] else x > p["goal_position"]
    if goal:
        return (p["velocity_penalty"] if p["velocity_penalty"] and abs(v) > p["velocity_threshold"] else 0.0), True
    return -1.0, False


def _acro_deriv(y, a, p):
    t1, t2, w1, w2 = y
    m1, m2, l1, lc1, lc2, g = p["m1"], p["m2"], p["l1"], p["lc1"], p["lc2"], p["g"]
    d1 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * math.cos(t2)) + p["i1"] + p["i2"]
    d2 = m2 * (lc2**2 + l1 * lc2 * math.cos(t2)) + p["i2"]
    phi2 = m2 * lc2 * g * math.cos(t1 + t2 - math.pi / 2)
    coriolis = 2 * m2 * l1 * lc2 * w2 * w1 * math.sin(t2)
    if p["coriolis_sign"] < 0:  # the book's sign
        phi1 = -m2 * l1 * lc2 * w2**2 * math.sin(t2) - coriolis + (m1 * lc1 + m2 * l1) * g * math.cos(t1 - math.pi / 2) + phi2
    else:  # RL-Library's Acrobot.java: -(a - b) where the book has -a - b
        phi1 = -(m2 * l1 * lc2 * w2**2 * math.sin(t2) - coriolis) + (m1 * lc1 + m2 * l1) * g * math.cos(t1 - math.pi / 2) + phi2
    dd2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * w1**2 * math.sin(t2) - phi2) / (m2 * lc2**2 + p["i2"] - d2**2 / d1)
    dd1 = -(d2 * dd2 + phi1) / d1
    return np.array([w1, w2, dd1, dd2])


def _rk4(f, y, h):
    k1 = f(y)
    k2 = f(y + h / 2 * k1)
    k3 = f(y + h / 2 * k2)
    k4 = f(y + h * k3)
    return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _wrap(x):
    while x > math.pi:
        x -= 2 * math.pi
    while x < -math.pi:
        x += 2 * math.pi
    return x


def acrobot_step(s, a, p):
    torque = p["torque"] * (2 * a / (p["n_actions"] - 1) - 1)
    f = lambda y: _acro_deriv(y, torque, p)  # noqa: E731
    y = np.array(s[:4], dtype=float)
    n = int(p["substeps"])
    if p["integrator"] == 0:
        y = _rk4(f, y, p["dt"])
    elif p["integrator"] == 1:  # explicit Euler, velocities clipped after each substep
        for _ in range(n):
            y = y + p["dt"] / n * f(y)
            y[2] = min(max(y[2], -p["max_vel1"]), p["max_vel1"])
            y[3] = min(max(y[3], -p["max_vel2"]), p["max_vel2"])
    else:  # RL-Library: velocities first, then angles with the new velocities; clipped once at the end
        for _ in range(n):
            acc = f(y)[2:]
            y[2:] = y[2:] + p["dt"] / n * acc
            y[:2] = y[:2] + p["dt"] / n * y[2:]
    y[2] = min(max(y[2], -p["max_vel1"]), p["max_vel1"])
    y[3] = min(max(y[3], -p["max_vel2"]), p["max_vel2"])
    if p["angle_limits"] == 0:
        y[0], y[1] = _wrap(y[0]), _wrap(y[1])
    else:  # a joint past +-pi is put back on the limit and stopped (RL-Library)
        for i in (1, 0):
            if abs(y[i]) > math.pi:
                y[i], y[i + 2] = math.copysign(math.pi, y[i]), 0.0
    s[:4] = y
    return (0.0, True) if -math.cos(y[0]) - math.cos(y[0] + y[1]) > p["l1"] else (-1.0, False)


def _cart_deriv(y, force, p):
    _, xd, th, thd = y
    total = p["mass_cart"] + p["mass_pole"]
    pml = p["mass_pole"] * p["half_length"]
    temp = (force + pml * thd**2 * math.sin(th)) / total
    thacc = (p["gravity"] * math.sin(th) - math.cos(th) * temp) / (p["half_length"] * (4 / 3 - p["mass_pole"] * math.cos(th) ** 2 / total))
    xacc = temp - pml * thacc * math.cos(th) / total
    return np.array([xd, xacc, thd, thacc])


def cart_pole_step(s, a, p):
    force = p["force_mag"] * (2 * a / (p["n_actions"] - 1) - 1)
    f = lambda y: _cart_deriv(y, force, p)  # noqa: E731
    y = np.array(s[:4], dtype=float)
    n = int(p["substeps"])
    for _ in range(n):
        y = _rk4(f, y, p["dt"] / n) if p["integrator"] == 0 else y + p["dt"] / n * f(y)
    s[:4] = y
    fail = abs(y[0]) > p["x_threshold"] or abs(y[2]) > p["theta_threshold"]
    return (p["fail_reward"] if fail else 1.0), bool(fail)


def _output_layer(out, a: int, mode: str) -> np.ndarray:
    """The output layer's activation once action ``a`` is chosen (``policy.output``)."""
    if mode == "tanh":
        return out
    code = np.zeros_like(out)
    code[a] = out[a] if mode == "winner" else 1.0
    return code


def reset_state(task: Task, p) -> np.ndarray:
    if task.family == "mountain_car":
        return np.array([p["start_position"], p["start_velocity"], 0.0, 0.0])
    if task.family == "acrobot":
        return np.zeros(4)
    return np.array([0.0, 0.0, p["start_theta"], 0.0])


STEPS = {"mountain_car": (mc_step, _mc), "acrobot": (acrobot_step, _ac), "cart_pole": (cart_pole_step, _cp)}


def _decide(rule: RuleSettings, W, u, s, p, step, rng, d, obs):
    """One decision: the policy on ``u``, the tie-break, the output layer, the environment's step, and
    the rule's inputs: ``pre`` and, for Eq. 1/2, the look-ahead's ``out_n`` / ``pre_n`` (unmodified weights)."""
    net = W @ u
    out = np.tanh(net)
    v = net if rule.argmax == "net" else out
    ties = np.flatnonzero(v == v.max())
    a = int(ties[0]) if len(ties) == 1 else int(ties[_randint_kernel(rng, len(ties))])
    out = _output_layer(out, a, rule.output)
    r, done = step(s, a, p)
    un = np.concatenate([obs(s), [1.0], out])
    pre = u.copy()
    if rule.recurrent_pre == "current":
        pre[d + 1:] = out
    out_n = pre_n = None
    if rule.form in (1, 2):
        net_n = W @ un
        out_n = np.tanh(net_n)
        out_n = _output_layer(out_n, int(np.argmax(net_n if rule.argmax == "net" else out_n)), rule.output)
        pre_n = un.copy()
        if rule.recurrent_pre == "current":
            pre_n[d + 1:] = out_n
    return out, r, done, un, pre, out_n, pre_n


def _abcd_change(rule: RuleSettings, coef: np.ndarray, pre: np.ndarray, post: np.ndarray, rs: float) -> np.ndarray:
    """The ABCD rules' weight changes ``dW[j, k]`` from the definition (Najarro & Risi's ``ABCD_lr``):
    ``(m * eta) * (A pre_k post_j + B pre_k + C post_j + D)``; ``coef[j, k]`` = that synapse's
    ``(A, B, C, eta, D)``; ``m`` the scaled reward under ``rule.modulation=reward``, else 1."""
    A, B, C, eta, D = (coef[..., i] for i in range(5))
    m = rs if rule.modulation == "reward" else 1.0
    P, Q = pre[None, :], post[:, None]
    return (m * eta) * (A * P * Q + B * P + C * Q + D)


def _normalised(rule: RuleSettings, W):
    """``W / max|W|`` after a step's update under ``rule.normalise=max_abs`` (Najarro & Risi's), else ``W``."""
    if rule.normalise == "max_abs" and np.abs(W).max() > 0:
        return W / np.abs(W).max()
    return W


def reference_abcd_trial(task: Task, rule: RuleSettings, w, n_episodes: int, seed: int, individual: int = 0, trial: int = 0):
    """One RL trial with an ABCD rule (``rule.form`` 4: one coefficient set for every synapse; 5: one per
    synapse, ``w`` read as ``[n_out, n_in, 5]``), in plain Python, written from the definition: every synapse's
    change from the same ``pre``/``post``, applied to the whole matrix at once; then, under
    ``rule.normalise=max_abs``, ``W / max |W|``. Returns ``(returns[E], steps[E], final policy weights)``."""
    step, module = STEPS[task.family]
    d, n = task.obs_dim, task.n_actions
    n_in = d + 1 + n
    W = np.full((n, n_in), rule.init_weight)
    w = np.asarray(w, dtype=float)
    coef = np.broadcast_to(w, (n, n_in, 5)) if rule.form == 4 else w.reshape(n, n_in, 5)
    rng = np.array([stream_seed(np.uint64(seed), individual, trial)], dtype=np.uint64)
    obs = lambda s: (s[task.obs_idx] - task.obs_center[task.obs_idx]) / task.obs_half[task.obs_idx]  # noqa: E731
    rets, steps = np.zeros(n_episodes), np.zeros(n_episodes, dtype=np.int64)
    o_prev = np.zeros(n)
    for ep in range(n_episodes):
        p = _named(module, task.levels[(ep // task.block) % task.levels.shape[0]])
        s = reset_state(task, p)
        if rule.reset_policy_state:
            o_prev = np.zeros(n)
        u = np.concatenate([obs(s), [1.0], o_prev])
        total, t = 0.0, 0
        while True:
            out, r, done, un, pre, _, _ = _decide(rule, W, u, s, p, step, rng, d, obs)
            total += r
            t += 1
            W = W + _abcd_change(rule, coef, pre, out, r / task.reward_scale)
            W = _normalised(rule, W)
            if done or t >= task.max_steps:
                break
            u = un
        o_prev = out
        rets[ep], steps[ep] = total, t
    return rets, steps, W


def reference_trial(task: Task, rule: RuleSettings, w, n_episodes: int, seed: int, individual: int = 0, trial: int = 0):
    """One RL trial in plain Python; returns ``(returns[E], steps[E], final policy weights)``.
    ``rule.update=sync`` goes to :func:`reference_sync_trial`, the ABCD forms to :func:`reference_abcd_trial`. An outside
    form (:mod:`plasticrl.kernels.rule_form`) takes each synapse's change from its module's ``synapse``, called in
    Python; everything around it (order, resets, episodes, ties) is this function's."""
    outside = rule.form.module.synapse.py_func if rule.outside else None
    if outside is None and rule.form >= 4:
        return reference_abcd_trial(task, rule, w, n_episodes, seed, individual, trial)
    if rule.update == "sync":
        return reference_sync_trial(task, rule, w, n_episodes, seed, individual, trial)
    step, module = STEPS[task.family]
    d, n = task.obs_dim, task.n_actions
    n_in = d + 1 + n
    W = np.full((n, n_in), rule.init_weight)
    cols = list(range(d)) + list(range(d + 1, n_in))
    cols = cols + [d] if rule.bias_position == "last" else [d] + cols
    if rule.order_major == "output":
        order = [(j, k) for j in range(n) for k in cols]
    else:
        order = [(j, k) for k in cols for j in range(n)]
    m = rule.window
    rng = np.array([stream_seed(np.uint64(seed), individual, trial)], dtype=np.uint64)
    obs = lambda s: (s[task.obs_idx] - task.obs_center[task.obs_idx]) / task.obs_half[task.obs_idx]  # noqa: E731
    w = np.asarray(w, dtype=float)
    rets, steps = np.zeros(n_episodes), np.zeros(n_episodes, dtype=np.int64)
    o_prev, y = np.zeros(n), 0.0
    for ep in range(n_episodes):
        p = _named(module, task.levels[(ep // task.block) % task.levels.shape[0]])
        s = reset_state(task, p)
        if rule.reset_policy_state:
            o_prev = np.zeros(n)
        if rule.state_reset == "episode":
            y = 0.0
        hist = {key: [[0.0] * m for _ in order] for key in ("pre", "post", "theta")}
        r_hist = [0.0] * m
        u = np.concatenate([obs(s), [1.0], o_prev])
        total, t = 0.0, 0
        while True:
            out, r, done, un, pre, out_n, pre_n = _decide(rule, W, u, s, p, step, rng, d, obs)
            total += r
            t += 1
            rs = r / task.reward_scale
            if rule.state_reset == "step":
                y = 0.0
            if rule.form == 1:
                r_hist = [rs] + r_hist[:-1]
            for idx, (j, k) in enumerate(order):
                if rule.state_reset == "synapse":
                    y = 0.0
                if outside is not None:
                    y = float(outside(float(pre[k]), float(out[j]), float(W[j, k]), rs, w, y))
                    W[j, k] += y
                    continue
                if rule.form == 3:
                    inputs = [pre[k], out[j], W[j, k], rs]
                elif rule.form == 2:
                    inputs = [pre_n[k], out_n[j], pre[k], out[j], W[j, k], rs]
                else:
                    for key, val in (("pre", pre[k]), ("post", out[j]), ("theta", W[j, k])):
                        hist[key][idx] = [val] + hist[key][idx][:-1]
                    inputs = [pre_n[k], *hist["pre"][idx], out_n[j], *hist["post"][idx], *hist["theta"][idx], *r_hist]
                x = float(np.dot(w[:-2], inputs)) + w[-2] + w[-1] * y
                y = 8 * x / (1 + abs(x))
                W[j, k] += y
            W = _normalised(rule, W)
            if done or t >= task.max_steps:
                break
            u = un
        o_prev = out
        rets[ep], steps[ep] = total, t
    return rets, steps, W


def reference_sync_trial(task: Task, rule: RuleSettings, w, n_episodes: int, seed: int, individual: int = 0, trial: int = 0):
    """One RL trial with a *synchronous* rule (``rule.update=sync``), in plain Python, written from the
    definition: at each step every synapse ``(j, k)`` computes its change from the same snapshot of the
    weights (``theta_t``), the same pre/post, and its *own* previous output ``Y[j, k]`` as the recurrent
    input; only then are all changes applied. No synapse order appears. ``rule.state_reset``:
    ``synapse`` = no recurrent input, ``episode`` = ``Y = 0`` at each episode start, ``trial`` = once.
    Returns ``(returns[E], steps[E], final policy weights)``."""
    step, module = STEPS[task.family]
    d, n = task.obs_dim, task.n_actions
    n_in = d + 1 + n
    W = np.full((n, n_in), rule.init_weight)
    synapses = [(j, k) for j in range(n) for k in range(n_in)]
    recurrent = rule.state_reset in ("episode", "trial")
    m = rule.window
    rng = np.array([stream_seed(np.uint64(seed), individual, trial)], dtype=np.uint64)
    obs = lambda s: (s[task.obs_idx] - task.obs_center[task.obs_idx]) / task.obs_half[task.obs_idx]  # noqa: E731
    w = np.asarray(w, dtype=float)
    squash = lambda x: 8 * x / (1 + abs(x))  # noqa: E731
    rets, steps = np.zeros(n_episodes), np.zeros(n_episodes, dtype=np.int64)
    o_prev = np.zeros(n)
    Y = {syn: 0.0 for syn in synapses}
    for ep in range(n_episodes):
        p = _named(module, task.levels[(ep // task.block) % task.levels.shape[0]])
        s = reset_state(task, p)
        if rule.reset_policy_state:
            o_prev = np.zeros(n)
        if rule.state_reset == "episode":
            Y = {syn: 0.0 for syn in synapses}
        hist = {syn: {"pre": [0.0] * m, "post": [0.0] * m, "theta": [0.0] * m} for syn in synapses}
        r_hist = [0.0] * m
        u = np.concatenate([obs(s), [1.0], o_prev])
        total, t = 0.0, 0
        while True:
            out, r, done, un, pre, out_n, pre_n = _decide(rule, W, u, s, p, step, rng, d, obs)
            total += r
            t += 1
            rs = r / task.reward_scale
            theta = W.copy()  # theta_t: what every synapse reads
            r_hist = [rs] + r_hist[:-1]
            change = {}
            for j, k in synapses:
                if rule.form == 3:
                    inputs = [pre[k], out[j], theta[j, k], rs]
                elif rule.form == 2:
                    inputs = [pre_n[k], out_n[j], pre[k], out[j], theta[j, k], rs]
                else:
                    h = hist[(j, k)]
                    h["pre"] = [pre[k]] + h["pre"][:-1]
                    h["post"] = [out[j]] + h["post"][:-1]
                    h["theta"] = [theta[j, k]] + h["theta"][:-1]
                    inputs = [pre_n[k], *h["pre"], out_n[j], *h["post"], *h["theta"], *r_hist]
                x = float(np.dot(w[:-2], inputs)) + w[-2] + w[-1] * (Y[(j, k)] if recurrent else 0.0)
                change[(j, k)] = squash(x)
            for j, k in synapses:
                W[j, k] = theta[j, k] + change[(j, k)]
                if recurrent:
                    Y[(j, k)] = change[(j, k)]
            W = _normalised(rule, W)
            if done or t >= task.max_steps:
                break
            u = un
        o_prev = out
        rets[ep], steps[ep] = total, t
    return rets, steps, W
