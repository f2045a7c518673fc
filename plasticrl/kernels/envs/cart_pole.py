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

from numba import njit

from plasticrl.kernels.simd.generic import anyof, floor, ld, niter, per_step, sincos, st, where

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
def _accel(theta, theta_dot, force, params, z=0.0, mc=0):
    """``(x'', theta'')`` of Barto et al. 1983: generic over a float or lane vectors."""
    mp = ld(params, MPOLE, z)
    hl = ld(params, HALF_LEN, z)
    total = ld(params, MCART, z) + mp
    pml = mp * hl
    s, c = sincos(theta, mc)
    temp = (force + pml * theta_dot * theta_dot * s) / total
    thetaacc = (ld(params, GRAV, z) * s - c * temp) / (hl * (4.0 / 3.0 - mp * c * c / total))
    xacc = temp - pml * thetaacc * c / total
    return xacc, thetaacc


@per_step
def step(state, action, params, z=0.0, mc=0):
    """Advance one decision; returns ``(reward, terminal)``. Generic (:mod:`plasticrl.kernels.simd.generic`); the
    integrator switch is a select."""
    f = ld(params, FORCE, z) * (2.0 * action / (ld(params, N_ACT, z) - 1.0) - 1.0)
    x = ld(state, 0, z)
    xd = ld(state, 1, z)
    th = ld(state, 2, z)
    thd = ld(state, 3, z)
    nsub = floor(ld(params, SUBSTEPS, z))
    h = ld(params, DT, z) / nsub
    rk = ld(params, INTEGRATOR, z) == 0.0
    any_rk = anyof(rk)
    for i in range(niter(nsub, mc)):
        live = nsub > float(i)
        a1, b1 = _accel(th, thd, f, params, z, mc)
        x2 = x + h * xd  # Euler
        xd2 = xd + h * a1
        th2 = th + h * thd
        thd2 = thd + h * b1
        if any_rk:  # RK4; the stage velocities are xd + 0.5 h a1, xd + 0.5 h a2, xd + h a3 (and theta's alike)
            a2, b2 = _accel(th + 0.5 * h * thd, thd + 0.5 * h * b1, f, params, z, mc)
            a3, b3 = _accel(th + 0.5 * h * (thd + 0.5 * h * b1), thd + 0.5 * h * b2, f, params, z, mc)
            a4, b4 = _accel(th + h * (thd + 0.5 * h * b2), thd + h * b3, f, params, z, mc)
            x2 = where(rk, x + h / 6.0 * (xd + 2.0 * (xd + 0.5 * h * a1) + 2.0 * (xd + 0.5 * h * a2) + (xd + h * a3)), x2)
            th2 = where(rk, th + h / 6.0 * (thd + 2.0 * (thd + 0.5 * h * b1) + 2.0 * (thd + 0.5 * h * b2) + (thd + h * b3)),
                        th2)
            xd2 = where(rk, xd + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4), xd2)
            thd2 = where(rk, thd + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4), thd2)
        x = where(live, x2, x)
        xd = where(live, xd2, xd)
        th = where(live, th2, th)
        thd = where(live, thd2, thd)
    st(state, 0, x)
    st(state, 1, xd)
    st(state, 2, th)
    st(state, 3, thd)
    xt = ld(params, X_THR, z)
    tt = ld(params, TH_THR, z)
    fail = (x < -xt) | (x > xt) | (th < -tt) | (th > tt)
    return where(fail, ld(params, FAIL_R, z), 1.0), fail
