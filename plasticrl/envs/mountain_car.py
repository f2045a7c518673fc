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

import numpy as np
from numba import njit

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


@njit(cache=True, error_model="numpy")
def step(state, action, params):
    """Advance one decision; returns ``(reward, terminal)``."""
    x = state[0]
    v = state[1]
    throttle = 2.0 * action / (params[N_ACT] - 1.0) - 1.0
    v += throttle * params[FORCE] - params[GRAVITY] * np.cos(3.0 * x)
    vmax = params[MAX_SPEED]
    if v > vmax:
        v = vmax
    elif v < -vmax:
        v = -vmax
    x += v
    if x < params[MIN_POS]:
        x = params[MIN_POS]
    elif x > params[MAX_POS]:
        x = params[MAX_POS]
    if x == params[MIN_POS] and v < 0.0:
        v = 0.0
    state[0] = x
    state[1] = v
    if params[GOAL_INCL] != 0.0:
        goal = x >= params[GOAL_POS]
    else:
        goal = x > params[GOAL_POS]
    if goal:
        if params[VP_PENALTY] != 0.0 and abs(v) > params[VP_THRESH]:
            return params[VP_PENALTY], True
        return 0.0, True
    return -1.0, False
