"""Dispatch from a task family id to its jitted ``reset`` / ``step``, and the shared ``observe``."""

from numba import njit

from . import acrobot, cart_pole, mountain_car

MOUNTAIN_CAR, ACROBOT, CART_POLE = 0, 1, 2
MAX_STATE = 4


@njit(cache=True, error_model="numpy")
def env_reset(family, state, params):
    if family == MOUNTAIN_CAR:
        mountain_car.reset(state, params)
    elif family == ACROBOT:
        acrobot.reset(state, params)
    else:
        cart_pole.reset(state, params)


@njit(cache=True, error_model="numpy")
def env_step(family, state, action, params):
    """One decision of the family's dynamics: ``(reward, terminal)``."""
    if family == MOUNTAIN_CAR:
        return mountain_car.step(state, action, params)
    elif family == ACROBOT:
        return acrobot.step(state, action, params)
    return cart_pole.step(state, action, params)


@njit(cache=True, error_model="numpy")
def observe(state, obs_idx, center, half, out):
    """Write the observed state variables, as ``(s - center) / half``, into ``out[:len(obs_idx)]``."""
    for k in range(obs_idx.shape[0]):
        i = obs_idx[k]
        out[k] = (state[i] - center[i]) / half[i]
