"""Dispatch from a task family id to its jitted ``reset`` / ``step``, the shared ``observe``, and the
task's face towards every kernel (:class:`TaskParams`)."""

from typing import NamedTuple

import numpy as np
from numba import njit

from ..simd.generic import ld, st
from . import acrobot, cart_pole, mountain_car

MOUNTAIN_CAR, ACROBOT, CART_POLE = 0, 1, 2
MAX_STATE = 4


class TaskParams(NamedTuple):
    """What a trial kernel reads of a task, built once by :attr:`plasticrl.envs.Task.params`."""

    family: int  # MOUNTAIN_CAR | ACROBOT | CART_POLE
    levels: np.ndarray  # float64 [L, n_params]: physics per difficulty level
    block: int  # episodes per level before the schedule moves on
    max_steps: int  # the step cap of an episode
    obs_idx: np.ndarray  # int64: observed state variables
    obs_center: np.ndarray  # float64 per state variable
    obs_half: np.ndarray  # float64 per state variable
    n_actions: int
    reward_scale: float  # the rule sees r / reward_scale


@njit(cache=True, error_model="numpy")
def env_reset(family, state, params):
    """The family's start state into ``state`` (a float row: lanes start their episodes one by one)."""
    if family == MOUNTAIN_CAR:
        mountain_car.reset(state, params)
    elif family == ACROBOT:
        acrobot.reset(state, params)
    elif family == CART_POLE:
        cart_pole.reset(state, params)
    else:
        raise ValueError("unknown task family")


@njit(cache=True, error_model="numpy")
def env_step(family, state, action, params, z=0.0, mc=0):
    """One decision of the family's dynamics: ``(reward, terminal)``; generic over a float state row or
    lane vectors (:mod:`plasticrl.simd.generic`)."""
    if family == MOUNTAIN_CAR:
        return mountain_car.step(state, action, params, z, mc)
    if family == ACROBOT:
        return acrobot.step(state, action, params, z, mc)
    if family != CART_POLE:
        raise ValueError("unknown task family")
    return cart_pole.step(state, action, params, z, mc)


@njit(cache=True, error_model="numpy")
def observe(state, obs_idx, center, half, out, z=0.0):
    """Write the observed state variables, as ``(s - center) / half``, into ``out[:len(obs_idx)]``."""
    for k in range(obs_idx.shape[0]):
        i = obs_idx[k]
        st(out, k, (ld(state, i, z) - center[i]) / half[i])
