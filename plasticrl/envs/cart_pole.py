"""Cart pole balancing (Barto, Sutton & Anderson 1983), as set up by Gomez et al. 2008 (JMLR 9).

State ``[x, x_dot, theta, theta_dot]``; the frictionless equations of Barto et al. 1983 (the same as
gymnasium's ``CartPole-v1``). Force ``force_mag * (2a/(n-1) - 1)``: two actions give +-10 N (the
paper does not state its action set; two outputs, bang-bang, is gymnasium's and the usual discrete
reading of Gomez et al.'s continuous |F| <= 10 N).

Integrator, chosen by ``params[INTEGRATOR]``: ``0`` (default) ``substeps`` RK4 steps of
``dt / substeps`` (Gomez et al.: RK4 at 0.01 s, a decision every 0.02 s); ``1``: Euler steps
(``substeps=1`` is exactly gymnasium's ``kinematics_integrator="euler"`` step).

Episode: starts at ``x = 0`` with the pole at ``start_theta`` (4 degrees, Gomez et al.), velocities 0;
fails when ``|x| > x_threshold`` (2.4 m) or ``|theta| > theta_threshold`` (12 degrees). Every step,
the failing one included, pays +1 (gymnasium's convention), so the return is the number of steps;
success is the trial loop's cap of 100,000 steps.
"""

import numpy as np
from numba import njit

STATE_NAMES = ("x", "x_dot", "theta", "theta_dot")
PARAM_NAMES = (
    "gravity",
    "mass_cart",
    "mass_pole",
    "half_length",
    "force_mag",
    "dt",
    "integrator",
    "substeps",
    "x_threshold",
    "theta_threshold",
    "start_theta",
    "n_actions",
    "fail_reward",
)
CHOICES = {"integrator": (0, 1)}  # 0: RK4 substeps; 1: Euler substeps
GRAV, MCART, MPOLE, HALF_LEN, FORCE, DT, INTEGRATOR, SUBSTEPS, X_THR, TH_THR, START_TH, N_ACT, FAIL_R = range(len(PARAM_NAMES))


@njit(cache=True, error_model="numpy")
def reset(state, params):
    state[0] = 0.0
    state[1] = 0.0
    state[2] = params[START_TH]
    state[3] = 0.0


@njit(cache=True, error_model="numpy")
def _accel(theta, theta_dot, force, params):
    total = params[MCART] + params[MPOLE]
    pml = params[MPOLE] * params[HALF_LEN]
    c = np.cos(theta)
    s = np.sin(theta)
    temp = (force + pml * theta_dot * theta_dot * s) / total
    thetaacc = (params[GRAV] * s - c * temp) / (params[HALF_LEN] * (4.0 / 3.0 - params[MPOLE] * c * c / total))
    xacc = temp - pml * thetaacc * c / total
    return xacc, thetaacc


@njit(cache=True, error_model="numpy")
def step(state, action, params):
    """Advance one decision; returns ``(reward, terminal)``."""
    f = params[FORCE] * (2.0 * action / (params[N_ACT] - 1.0) - 1.0)
    x = state[0]
    xd = state[1]
    th = state[2]
    thd = state[3]
    n = int(params[SUBSTEPS])
    h = params[DT] / n
    for _ in range(n):
        if params[INTEGRATOR] == 0.0:
            a1, b1 = _accel(th, thd, f, params)
            a2, b2 = _accel(th + 0.5 * h * thd, thd + 0.5 * h * b1, f, params)
            a3, b3 = _accel(th + 0.5 * h * (thd + 0.5 * h * b1), thd + 0.5 * h * b2, f, params)
            a4, b4 = _accel(th + h * (thd + 0.5 * h * b2), thd + h * b3, f, params)
            # velocities at the four stages (dx/dt = xd, dtheta/dt = thd)
            xd1 = xd
            xd2 = xd + 0.5 * h * a1
            xd3 = xd + 0.5 * h * a2
            xd4 = xd + h * a3
            th1 = thd
            th2 = thd + 0.5 * h * b1
            th3 = thd + 0.5 * h * b2
            th4 = thd + h * b3
            x = x + h / 6.0 * (xd1 + 2.0 * xd2 + 2.0 * xd3 + xd4)
            th = th + h / 6.0 * (th1 + 2.0 * th2 + 2.0 * th3 + th4)
            xd = xd + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            thd = thd + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        else:
            xacc, thacc = _accel(th, thd, f, params)
            x = x + h * xd
            xd = xd + h * xacc
            th = th + h * thd
            thd = thd + h * thacc
    state[0] = x
    state[1] = xd
    state[2] = th
    state[3] = thd
    if x < -params[X_THR] or x > params[X_THR] or th < -params[TH_THR] or th > params[TH_THR]:
        return params[FAIL_R], True
    return 1.0, False
