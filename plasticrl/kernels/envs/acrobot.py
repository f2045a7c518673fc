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

from plasticrl.kernels.simd.generic import anyof, cos, fabs, floor, ld, niter, not_, per_step, sincos, st, where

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
def _accel(t1, t2, dt1, dt2, a, params, z=0.0, mc=0):
    """The angular accelerations (Sutton & Barto 1998): generic over a float or lane vectors."""
    m1 = ld(params, M1, z)
    m2 = ld(params, M2, z)
    l1 = ld(params, L1, z)
    lc1 = ld(params, LC1, z)
    lc2 = ld(params, LC2, z)
    g = ld(params, G, z)
    i1 = ld(params, I1, z)
    i2 = ld(params, I2, z)
    s2, c2 = sincos(t2, mc)
    d1 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2
    d2 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2
    phi2 = m2 * lc2 * g * cos(t1 + t2 - np.pi / 2.0, mc)
    phi1 = (
        -m2 * l1 * lc2 * dt2 * dt2 * s2
        + ld(params, CORIOLIS, z) * 2.0 * m2 * l1 * lc2 * dt2 * dt1 * s2
        + (m1 * lc1 + m2 * l1) * g * cos(t1 - np.pi / 2.0, mc)
        + phi2
    )
    ddt2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * dt1 * dt1 * s2 - phi2) / (m2 * lc2 * lc2 + i2 - d2 * d2 / d1)
    ddt1 = -(d2 * ddt2 + phi1) / d1
    return ddt1, ddt2


@njit(cache=True, error_model="numpy")
def _wrap(x):
    """Into [-pi, pi] by whole turns (each lane as often as it needs; an infinite angle is left as it is)."""
    two_pi = 2.0 * np.pi
    while anyof((x > np.pi) & (x < np.inf)):
        x = where(x > np.pi, x - two_pi, x)
    while anyof((x < -np.pi) & (x > -np.inf)):
        x = where(x < -np.pi, x + two_pi, x)
    return x


@njit(cache=True, error_model="numpy")
def _clip(x, m):
    return where(x > m, m, where(x < -m, -m, x))


@per_step
def step(state, action, params, z=0.0, mc=0):
    """Advance one decision; returns ``(reward, terminal)``. Generic (:mod:`plasticrl.kernels.simd.generic`); the
    integrator switches are selects, so lanes on different readings step together."""
    a = ld(params, TORQUE, z) * (2.0 * action / (ld(params, N_ACT, z) - 1.0) - 1.0)
    t1 = ld(state, 0, z)
    t2 = ld(state, 1, z)
    w1 = ld(state, 2, z)
    w2 = ld(state, 3, z)
    integ = ld(params, INTEGRATOR, z)
    mv1 = ld(params, MAXV1, z)
    mv2 = ld(params, MAXV2, z)
    rk = integ == 0.0
    n1 = t1
    n2 = t2
    nw1 = w1
    nw2 = w2
    if anyof(rk):  # one RK4 step over dt, velocities clipped after it
        h = ld(params, DT, z)
        k1a, k1b = _accel(t1, t2, w1, w2, a, params, z, mc)
        k2t1 = w1 + 0.5 * h * k1a
        k2t2 = w2 + 0.5 * h * k1b
        k2a, k2b = _accel(t1 + 0.5 * h * w1, t2 + 0.5 * h * w2, k2t1, k2t2, a, params, z, mc)
        k3t1 = w1 + 0.5 * h * k2a
        k3t2 = w2 + 0.5 * h * k2b
        k3a, k3b = _accel(t1 + 0.5 * h * k2t1, t2 + 0.5 * h * k2t2, k3t1, k3t2, a, params, z, mc)
        k4t1 = w1 + h * k3a
        k4t2 = w2 + h * k3b
        k4a, k4b = _accel(t1 + h * k3t1, t2 + h * k3t2, k4t1, k4t2, a, params, z, mc)
        n1 = where(rk, t1 + h / 6.0 * (w1 + 2.0 * k2t1 + 2.0 * k3t1 + k4t1), n1)
        n2 = where(rk, t2 + h / 6.0 * (w2 + 2.0 * k2t2 + 2.0 * k3t2 + k4t2), n2)
        nw1 = where(rk, _clip(w1 + h / 6.0 * (k1a + 2.0 * k2a + 2.0 * k3a + k4a), mv1), nw1)
        nw2 = where(rk, _clip(w2 + h / 6.0 * (k1b + 2.0 * k2b + 2.0 * k3b + k4b), mv2), nw2)
    eu = not_(rk)
    if anyof(eu):  # Euler substeps: 1 explicit, velocities clipped after each; 2 semi-implicit, clipped once at the end
        semi = integ == 2.0
        nsub = floor(ld(params, SUBSTEPS, z))
        h = ld(params, DT, z) / nsub
        e1 = t1
        e2 = t2
        ew1 = w1
        ew2 = w2
        for i in range(niter(nsub, mc)):
            live = nsub > float(i)
            acc1, acc2 = _accel(e1, e2, ew1, ew2, a, params, z, mc)
            sw1 = ew1 + h * acc1
            sw2 = ew2 + h * acc2
            s1 = where(semi, e1 + h * sw1, e1 + h * ew1)
            s2 = where(semi, e2 + h * sw2, e2 + h * ew2)
            sw1 = where(semi, sw1, _clip(sw1, mv1))
            sw2 = where(semi, sw2, _clip(sw2, mv2))
            e1 = where(live, s1, e1)
            e2 = where(live, s2, e2)
            ew1 = where(live, sw1, ew1)
            ew2 = where(live, sw2, ew2)
        n1 = where(eu, e1, n1)
        n2 = where(eu, e2, n2)
        nw1 = where(eu, _clip(ew1, mv1), nw1)
        nw2 = where(eu, _clip(ew2, mv2), nw2)
    lim = ld(params, ANGLE_LIMITS, z) != 0.0  # RL-Library: a joint that passes +-pi stops there
    out2 = fabs(n2) > np.pi
    out1 = fabs(n1) > np.pi
    nw2 = where(lim & out2, 0.0, nw2)
    nw1 = where(lim & out1, 0.0, nw1)
    t1 = where(lim, where(out1, where(n1 > 0.0, np.pi, -np.pi), n1), _wrap(n1))
    t2 = where(lim, where(out2, where(n2 > 0.0, np.pi, -np.pi), n2), _wrap(n2))
    st(state, 0, t1)
    st(state, 1, t2)
    st(state, 2, nw1)
    st(state, 3, nw2)
    goal = -cos(t1, mc) - cos(t1 + t2, mc) > ld(params, L1, z)
    return where(goal, 0.0, -1.0), goal
