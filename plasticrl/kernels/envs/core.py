"""Dispatch from a task family to its jitted ``reset`` / ``step`` / observation, and the task's face
towards every kernel (:class:`TaskParams`).

``family`` is an int for a built-in family (one branch per family here, folded away where the kernel
knows it at compile time) or a :class:`~plasticrl.kernels.envs.family.FamilyHandle` for a family from outside
the package, which numba resolves at compile time to that module's own functions (each kernel is then
specialised for it). The same three functions serve Python callers (the gymnasium wrapper, tests).
"""

from typing import Any, NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from plasticrl.kernels.simd import vsplat, vstore, vwhere, vzero
from plasticrl.kernels.simd.generic import ld, per_step, st
from plasticrl.kernels.envs import acrobot, cart_pole, mountain_car
from plasticrl.kernels.envs.family import ACROBOT, CART_POLE, MAX_STATE, MOUNTAIN_CAR, FamilyHandle, FamilyType

__all__ = ["ACROBOT", "CART_POLE", "MAX_STATE", "MOUNTAIN_CAR", "TaskParams", "env_observe", "env_reset", "env_step",
           "observe"]


class TaskParams(NamedTuple):
    """What a trial kernel reads of a task, built once by :attr:`plasticrl.kernels.envs.Task.params`."""

    family: Any  # int (MOUNTAIN_CAR | ACROBOT | CART_POLE) or a FamilyHandle
    levels: np.ndarray  # float64 [L, n_params]: physics per difficulty level
    block: int  # episodes per level before the schedule moves on
    max_steps: int  # the step cap of an episode
    obs_idx: np.ndarray  # int64: observed variables
    obs_center: np.ndarray  # float64 per observable variable
    obs_half: np.ndarray  # float64 per observable variable
    n_actions: int
    reward_scale: float  # the rule sees r / reward_scale


@njit(cache=True, error_model="numpy")
def _builtin_reset(family, state, params):
    if family == MOUNTAIN_CAR:
        mountain_car.reset(state, params)
    elif family == ACROBOT:
        acrobot.reset(state, params)
    elif family == CART_POLE:
        cart_pole.reset(state, params)
    else:
        raise ValueError("unknown task family")


@per_step
def _builtin_step(family, state, action, params, z=0.0, mc=0):
    if family == MOUNTAIN_CAR:
        return mountain_car.step(state, action, params, z, mc)
    if family == ACROBOT:
        return acrobot.step(state, action, params, z, mc)
    if family != CART_POLE:
        raise ValueError("unknown task family")
    return cart_pole.step(state, action, params, z, mc)


@per_step
def observe(state, obs_idx, center, half, out, z=0.0):
    """Write the observed state variables, as ``(s - center) / half``, into ``out[:len(obs_idx)]``."""
    for k in range(obs_idx.shape[0]):
        i = obs_idx[k]
        st(out, k, (ld(state, i, z) - center[i]) / half[i])


def env_reset(family, state, params):
    """The family's start state into ``state`` (a float row: lanes start their episodes one by one)."""
    if isinstance(family, FamilyHandle):
        return family.module.reset(state, params)
    return _builtin_reset(family, state, params)


def env_step(family, state, action, params, z=0.0, mc=0):
    """One decision of the family's dynamics: ``(reward, terminal)``; generic over a float state row or
    lane vectors (:mod:`plasticrl.kernels.simd.generic`)."""
    if isinstance(family, FamilyHandle):
        return family.module.step(state, action, params, z, mc)
    return _builtin_step(family, state, action, params, z, mc)


def env_observe(family, state, obs_idx, center, half, out, z=0.0, mc=0):
    """The observation ``(v - center) / half`` of the observed variables into ``out[:len(obs_idx)]``: the
    state variables themselves, or a family's ``observable(state, i, z, mc)``."""
    fn = getattr(family.module, "observable", None) if isinstance(family, FamilyHandle) else None
    if fn is None:
        return observe(state, obs_idx, center, half, out, z)
    for k in range(obs_idx.shape[0]):
        i = obs_idx[k]
        out[k] = (fn(state, i, z, mc) - center[i]) / half[i]


_BUILTIN = {MOUNTAIN_CAR: mountain_car, ACROBOT: acrobot, CART_POLE: cart_pole}
# These overloads are not inline="always" (numba's typed inlining): with it, the lane kernel's episodes stopped
# being reset (returns -1000, -1001, -1002 where the scalar kernel had -1000 three times; tests/test_lanes.py).
# Their bodies are one call, which LLVM inlines; the family's step itself is per_step.


def _module_of(family):
    """The family's module where numba knows it at compile time (an outside family's handle, or a built-in
    family's id as a constant of the kernel's closure), else None (a run-time id: the lane kernel's)."""
    if isinstance(family, FamilyType):
        return family.module
    if isinstance(family, types.IntegerLiteral):
        return _BUILTIN.get(family.literal_value)
    return None


@overload(env_reset, prefer_literal=True)
def _env_reset(family, state, params):
    module = _module_of(family)
    if module is not None:
        reset = module.reset
        return lambda family, state, params: reset(state, params)
    if isinstance(family, types.Integer):
        return lambda family, state, params: _builtin_reset(family, state, params)


@overload(env_step, prefer_literal=True)
def _env_step(family, state, action, params, z=0.0, mc=0):
    module = _module_of(family)
    if module is not None:
        step = module.step
        return lambda family, state, action, params, z=0.0, mc=0: step(state, action, params, z, mc)
    if isinstance(family, types.Integer):
        return lambda family, state, action, params, z=0.0, mc=0: _builtin_step(family, state, action, params, z, mc)


@overload(env_observe, prefer_literal=True)
def _env_observe(family, state, obs_idx, center, half, out, z=0.0, mc=0):
    fn = getattr(family.module, "observable", None) if isinstance(family, FamilyType) else None
    if fn is not None:
        def impl(family, state, obs_idx, center, half, out, z=0.0, mc=0):
            for k in range(obs_idx.shape[0]):
                i = obs_idx[k]
                st(out, k, (fn(state, i, z, mc) - center[i]) / half[i])
        return impl
    if isinstance(family, (FamilyType, types.Integer)):
        return lambda family, state, obs_idx, center, half, out, z=0.0, mc=0: observe(state, obs_idx, center, half, out, z)


@njit(cache=True, error_model="numpy")
def _probe(family, state, params, obs_idx, center, half, out, S, P, OUT, T, live):
    """One reset, step and observation of ``family`` on a float row and on lane rows, as the kernels use
    them (compiling this is the check; the numbers are not looked at)."""
    env_reset(family, state, params)
    r, done = env_step(family, state, 0, params)
    env_observe(family, state, obs_idx, center, half, out)
    z = vzero(4, 4)
    mc = (0, T, live)
    rv, dv = env_step(family, S, vsplat(0.0, z), P, z, mc)
    env_observe(family, S, obs_idx, center, half, OUT, z, mc)
    vstore(OUT, 0, vwhere(dv, 1.0, 0.0) + rv)
    return float(r) + (1.0 if done else 0.0)


def check_compiles(family, name: str, levels: np.ndarray, obs_idx, center, half) -> None:
    """An outside family's ``reset``/``step``/``observable`` compile for a float state row and for a lane
    vector, with the types the kernels need (``(float, bool)``; ``(LaneVec, LaneMask)``); else a one-line
    :class:`~plasticrl.errors.ConfigError` of ``task.family`` (numba's first informative line). Cached on disk
    per module digest, like the kernels."""
    from plasticrl.errors import ConfigError

    L, d = 4, obs_idx.shape[0]
    try:
        _probe(family, np.zeros(MAX_STATE), levels[0].copy(), obs_idx, center, half, np.zeros(max(d, 1)),
               np.zeros((MAX_STATE, L)), np.repeat(levels[0][:, None], L, axis=1), np.zeros((max(d, 1), L)),
               np.zeros((3, L)), np.zeros(L, dtype=np.int64))
    except Exception as err:  # numba's typing errors are many lines: keep the first informative one
        skip = ("Failed in ", "During:", "File ", "^", "- Resolution failure", "Rewrite", "raised from", "- argument")
        lines = [ln.strip() for ln in str(err).splitlines()]
        lines = [ln for ln in lines if ln and not ln.startswith(skip) and not set(ln) <= set("^ ")] or [type(err).__name__]
        text = " ".join(lines[:2])
        text = text if len(text) <= 240 else text[:237] + "..."
        raise ConfigError("task.family", f"family module {name!r}: reset/step/observable do not compile for a float "
                                         f"state row and a lane vector: {type(err).__name__}: {text}") from None
