"""Mountain car (Moore 1990; Sutton & Barto 1998, §8.2) and its velocity-penalty variant.

State ``[position, velocity]``. Physics (same as gymnasium's ``MountainCar-v0``)::

    v <- clip(v + force * (2a/(n-1) - 1) - gravity * cos(3x), -max_speed, max_speed)
    x <- clip(x + v, min_position, max_position);  v <- 0 if x hit the left wall moving left

Differences from gymnasium, all from the paper (Section 3.1) and all data in ``params``: the start
state is fixed (x = -pi/6, v = 0, not U(-0.6, -0.4)); the goal is ``x > 0.5`` (gymnasium: ``>=``;
``goal_inclusive=1`` gives gymnasium's test); the goal step pays 0 (gymnasium: -1). The 1000-step cap
is the trial loop's, not the environment's. With ``velocity_penalty != 0`` (mountain car VP and the
non-stationary task), reaching the goal with ``|v| > velocity_threshold`` pays ``velocity_penalty``
(-100) instead of 0; the episode ends either way.
"""


from numba import njit

from plasticrl.kernels.simd.generic import cos, fabs, ld, not_, per_step, st, where

STATE_NAMES = ("position", "velocity")
PARAM_NAMES = (
    "force",
    "gravity",
    "max_speed",
    "min_position",
    "max_position",
    "goal_position",
    "goal_inclusive",
    "velocity_penalty",
    "velocity_threshold",
    "start_position",
    "start_velocity",
    "n_actions",
)
FORCE, GRAVITY, MAX_SPEED, MIN_POS, MAX_POS, GOAL_POS, GOAL_INCL, VP_PENALTY, VP_THRESH, START_X, START_V, N_ACT = range(
    len(PARAM_NAMES)
)


@njit(cache=True, error_model="numpy")
def reset(state, params):
    state[0] = params[START_X]
    state[1] = params[START_V]


@per_step
def step(state, action, params, z=0.0, mc=0):
    """Advance one decision; returns ``(reward, terminal)``. Generic (:mod:`plasticrl.kernels.simd.generic`): a
    float state row and action, or lane vectors (``z`` the width witness, ``mc`` the lanes' math)."""
    x = ld(state, 0, z)
    v = ld(state, 1, z)
    throttle = 2.0 * action / (ld(params, N_ACT, z) - 1.0) - 1.0
    v = v + (throttle * ld(params, FORCE, z) - ld(params, GRAVITY, z) * cos(3.0 * x, mc))
    vmax = ld(params, MAX_SPEED, z)
    v = where(v > vmax, vmax, where(v < -vmax, -vmax, v))
    x = x + v
    lo = ld(params, MIN_POS, z)
    hi = ld(params, MAX_POS, z)
    x = where(x < lo, lo, where(x > hi, hi, x))
    v = where((x == lo) & (v < 0.0), 0.0, v)
    st(state, 0, x)
    st(state, 1, v)
    goal_pos = ld(params, GOAL_POS, z)
    incl = ld(params, GOAL_INCL, z) != 0.0
    goal = (incl & (x >= goal_pos)) | (not_(incl) & (x > goal_pos))
    pen = ld(params, VP_PENALTY, z)
    penalised = (pen != 0.0) & (fabs(v) > ld(params, VP_THRESH, z))
    return where(goal, where(penalised, pen, 0.0), -1.0), goal
