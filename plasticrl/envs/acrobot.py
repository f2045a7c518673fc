"""Acrobot (Spong 1994; Sutton & Barto 1998, §11.3), the book's dynamics.

State ``[theta1, theta2, dtheta1, dtheta2]``; torque ``tau * (2a/(n-1) - 1)`` on the second joint
(``{-1, 0, 1}`` for three actions). Equations of motion as in Sutton & Barto 1998 (and gymnasium's
``Acrobot-v1`` with ``book_or_nips="book"``). Three integrators, chosen by ``params[INTEGRATOR]``:

* ``0`` (default): one RK4 step over the decision interval ``dt`` = 0.2 s, then angles wrapped to
  [-pi, pi] and velocities clipped to +-4pi / +-9pi -- exactly gymnasium's ``Acrobot-v1`` step;
* ``1``: ``substeps`` explicit Euler steps of ``dt / substeps`` (the book: 4 x 0.05 s), velocities
  clipped after each;
* ``2``: RL-Library's ``Acrobot.java`` loop: ``substeps`` semi-implicit Euler steps (velocities first,
  then the angles with the new velocities), velocities clipped once at the end.

Two more switches reproduce other implementations of the era: ``coriolis_sign`` (-1: the book's
``phi1 = -m2 l1 lc2 w2^2 sin t2 - 2 m2 l1 lc2 w1 w2 sin t2 + ...``; +1: RL-Library's
``-(m2 l1 lc2 w2^2 sin t2 - 2 m2 l1 lc2 w1 w2 sin t2)``, a flipped sign on the second term) and
``angle_limits`` (0: angles wrapped to [-pi, pi]; 1: RL-Library's "hard constraint": a joint that
passes +-pi is put back on the limit and its velocity set to 0). See ``docs/semantics.md`` for what
each does to the published rule and to SARSA.

Differences from gymnasium, from the paper: start at rest hanging down (all zeros; gymnasium draws
U(-0.1, 0.1)^4), 1000-step cap (the trial loop's), observations are the angles and velocities
themselves (gymnasium observes cos/sin pairs). Goal: ``-cos(theta1) - cos(theta1 + theta2) > 1``.
"""

import numpy as np
from numba import njit

STATE_NAMES = ("theta1", "theta2", "dtheta1", "dtheta2")
PARAM_NAMES = (
    "m1",
    "m2",
    "l1",
    "lc1",
    "lc2",
    "i1",
    "i2",
    "g",
    "max_vel1",
    "max_vel2",
    "torque",
    "dt",
    "integrator",
    "substeps",
    "n_actions",
    "coriolis_sign",
    "angle_limits",
)
(M1, M2, L1, LC1, LC2, I1, I2, G, MAXV1, MAXV2, TORQUE, DT, INTEGRATOR, SUBSTEPS, N_ACT, CORIOLIS,
 ANGLE_LIMITS) = range(len(PARAM_NAMES))
CHOICES = {"integrator": (0, 1, 2), "coriolis_sign": (-1, 1), "angle_limits": (0, 1)}  # switches among readings


@njit(cache=True, error_model="numpy")
def reset(state, params):
    state[0] = 0.0
    state[1] = 0.0
    state[2] = 0.0
    state[3] = 0.0


@njit(cache=True, error_model="numpy")
def _accel(t1, t2, dt1, dt2, a, params):
    m1 = params[M1]
    m2 = params[M2]
    l1 = params[L1]
    lc1 = params[LC1]
    lc2 = params[LC2]
    g = params[G]
    d1 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * np.cos(t2)) + params[I1] + params[I2]
    d2 = m2 * (lc2 * lc2 + l1 * lc2 * np.cos(t2)) + params[I2]
    phi2 = m2 * lc2 * g * np.cos(t1 + t2 - np.pi / 2.0)
    phi1 = (
        -m2 * l1 * lc2 * dt2 * dt2 * np.sin(t2)
        + params[CORIOLIS] * 2.0 * m2 * l1 * lc2 * dt2 * dt1 * np.sin(t2)
        + (m1 * lc1 + m2 * l1) * g * np.cos(t1 - np.pi / 2.0)
        + phi2
    )
    ddt2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * dt1 * dt1 * np.sin(t2) - phi2) / (
        m2 * lc2 * lc2 + params[I2] - d2 * d2 / d1
    )
    ddt1 = -(d2 * ddt2 + phi1) / d1
    return ddt1, ddt2


@njit(cache=True, error_model="numpy")
def _wrap(x):
    two_pi = 2.0 * np.pi
    while x > np.pi:
        x -= two_pi
    while x < -np.pi:
        x += two_pi
    return x


@njit(cache=True, error_model="numpy")
def _clip(x, m):
    if x > m:
        return m
    if x < -m:
        return -m
    return x


@njit(cache=True, error_model="numpy")
def step(state, action, params):
    """Advance one decision; returns ``(reward, terminal)``."""
    a = params[TORQUE] * (2.0 * action / (params[N_ACT] - 1.0) - 1.0)
    t1 = state[0]
    t2 = state[1]
    w1 = state[2]
    w2 = state[3]
    if params[INTEGRATOR] == 0.0:
        h = params[DT]
        k1a, k1b = _accel(t1, t2, w1, w2, a, params)
        k1t1, k1t2 = w1, w2
        k2t1 = w1 + 0.5 * h * k1a
        k2t2 = w2 + 0.5 * h * k1b
        k2a, k2b = _accel(t1 + 0.5 * h * k1t1, t2 + 0.5 * h * k1t2, k2t1, k2t2, a, params)
        k3t1 = w1 + 0.5 * h * k2a
        k3t2 = w2 + 0.5 * h * k2b
        k3a, k3b = _accel(t1 + 0.5 * h * k2t1, t2 + 0.5 * h * k2t2, k3t1, k3t2, a, params)
        k4t1 = w1 + h * k3a
        k4t2 = w2 + h * k3b
        k4a, k4b = _accel(t1 + h * k3t1, t2 + h * k3t2, k4t1, k4t2, a, params)
        t1 = t1 + h / 6.0 * (k1t1 + 2.0 * k2t1 + 2.0 * k3t1 + k4t1)
        t2 = t2 + h / 6.0 * (k1t2 + 2.0 * k2t2 + 2.0 * k3t2 + k4t2)
        w1 = w1 + h / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a)
        w2 = w2 + h / 6.0 * (k1b + 2.0 * k2b + 2.0 * k3b + k4b)
        w1 = _clip(w1, params[MAXV1])
        w2 = _clip(w2, params[MAXV2])
    else:  # Euler substeps: 1 explicit, velocities clipped after each; 2 semi-implicit, clipped once at the end
        semi = params[INTEGRATOR] == 2.0
        n = int(params[SUBSTEPS])
        h = params[DT] / n
        for _ in range(n):
            acc1, acc2 = _accel(t1, t2, w1, w2, a, params)
            if semi:
                w1 = w1 + h * acc1
                w2 = w2 + h * acc2
                t1 = t1 + h * w1
                t2 = t2 + h * w2
            else:
                t1 = t1 + h * w1
                t2 = t2 + h * w2
                w1 = _clip(w1 + h * acc1, params[MAXV1])
                w2 = _clip(w2 + h * acc2, params[MAXV2])
        w1 = _clip(w1, params[MAXV1])
        w2 = _clip(w2, params[MAXV2])
    if params[ANGLE_LIMITS] == 0.0:
        t1 = _wrap(t1)
        t2 = _wrap(t2)
    else:  # RL-Library: a joint that passes +-pi stops there
        if abs(t2) > np.pi:
            t2 = np.pi if t2 > 0.0 else -np.pi
            w2 = 0.0
        if abs(t1) > np.pi:
            t1 = np.pi if t1 > 0.0 else -np.pi
            w1 = 0.0
    state[0] = t1
    state[1] = t2
    state[2] = w1
    state[3] = w2
    if -np.cos(t1) - np.cos(t1 + t2) > params[L1]:
        return 0.0, True
    return -1.0, False
