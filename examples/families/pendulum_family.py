"""gymnasium's ``Pendulum-v1`` as a plasticrl task family, from outside the package.

A task YAML names it by module path (``task.family: pendulum_family``, ``conf/task/pendulum.yaml``); the
CLI finds this file beside its ``--config-dir`` (``plasticrl --config-dir examples/families/conf
task=pendulum``), or anywhere on ``PYTHONPATH``. What a family declares: :mod:`plasticrl.kernels.envs.family`.

Dynamics (gymnasium ``classic_control/pendulum.py``, the same float operations in the same order)::

    cost  = angle_normalize(th)**2 + 0.1 * thdot**2 + 0.001 * u**2;  reward = -cost
    thdot <- clip(thdot + (3 g / (2 l) * sin(th) + 3 / (m l**2) * u) * dt, -max_speed, max_speed)
    th    <- th + thdot * dt

Departures, all data: the torque is one of ``n_actions`` evenly spaced values in
``[-max_torque, max_torque]`` (3 actions: -2, 0, 2); the start state is fixed (``start_theta``,
``start_theta_dot``: hanging at rest, not gymnasium's uniform draw); ``angle_normalize`` is written with
``floor`` (the lanes have no vector ``fmod``), which may differ from numpy's ``%`` in the last bit of the
cost; gymnasium's float32 action makes its ``0.001 * u**2`` a float32 (4.0000002e-3 for |u| = 2), ours is
float64. No terminal state: the task's ``max_steps`` (200, gymnasium's ``TimeLimit``) ends an episode.

Observables ``cos_theta, sin_theta, theta_dot`` (gymnasium's observation); the paper's partial
observability keeps the angle's cosine and sine and drops the velocity.

Every function is written once in :mod:`plasticrl.kernels.simd.generic`'s vocabulary: numba compiles it for a
float64 (the scalar kernel) and for a lane vector (the lane kernel), byte-identical.
"""

import math

from numba import njit

from plasticrl.kernels.simd.generic import floor, ld, sincos, splat, st, where

STATE_NAMES = ("theta", "theta_dot")
OBS_NAMES = ("cos_theta", "sin_theta", "theta_dot")
PARAM_NAMES = ("max_speed", "max_torque", "dt", "g", "m", "l", "start_theta", "start_theta_dot", "n_actions")
MAX_SPEED, MAX_TORQUE, DT, G, M, LEN, START_TH, START_THDOT, N_ACT = range(len(PARAM_NAMES))
PI = math.pi
TWO_PI = 2.0 * math.pi


@njit(error_model="numpy")
def reset(state, params):
    state[0] = params[START_TH]
    state[1] = params[START_THDOT]


@njit(error_model="numpy")
def step(state, action, params, z=0.0, mc=0):
    """One decision: ``(reward, terminal)``; ``terminal`` is never set."""
    th = ld(state, 0, z)
    thdot = ld(state, 1, z)
    g, m, l, dt = ld(params, G, z), ld(params, M, z), ld(params, LEN, z), ld(params, DT, z)
    u = ld(params, MAX_TORQUE, z) * (2.0 * action / (ld(params, N_ACT, z) - 1.0) - 1.0)
    a = th + PI
    norm = (a - floor(a / TWO_PI) * TWO_PI) - PI
    cost = norm * norm + 0.1 * (thdot * thdot) + 0.001 * (u * u)
    sin_th, _ = sincos(th, mc)
    thdot = thdot + (3.0 * g / (2.0 * l) * sin_th + 3.0 / (m * (l * l)) * u) * dt
    vmax = ld(params, MAX_SPEED, z)
    thdot = where(thdot > vmax, vmax, where(thdot < -vmax, -vmax, thdot))
    th = th + thdot * dt
    st(state, 0, th)
    st(state, 1, thdot)
    never = splat(0.0, z) != 0.0  # a False of the state's kind (a bool, or a lane mask)
    return -cost, never


@njit(error_model="numpy")
def observable(state, i, z=0.0, mc=0):
    """Observable ``i`` of :data:`OBS_NAMES`."""
    if i == 2:
        return ld(state, 1, z)
    sin_th, cos_th = sincos(ld(state, 0, z), mc)
    return cos_th if i == 0 else sin_th


def bounds(col):
    """``(low, high)`` of every observable over the params columns (the gymnasium wrapper's Box)."""
    vmax = float(max(abs(col["max_speed"]).max(), abs(col["start_theta_dot"]).max()))
    return [-1.0, -1.0, -vmax], [1.0, 1.0, vmax]
