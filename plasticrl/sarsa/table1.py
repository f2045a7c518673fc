"""Table 1 (Section 4): target performance on mountain car and mountain car VP at p = 0, 0.5, 1.

Gravity is ``0.005 * p`` (``docs/semantics.md``), the start ``x = -pi/6, v = 0``, the 1000-step cap.
Two numbers per cell:

* ``sarsa_best`` — the paper's method: the best return over all episodes and all trials of
  SARSA(lambda) with full state, over a small sweep of its settings (:func:`sarsa_best`);
* ``exact_optimum`` — the optimal return of the deterministic task, by a search over the dynamics
  (:func:`exact_optimum`).

The search is a breadth-first search over the exact dynamics (the engine's own ``env_step``) with
duplicate detection on a fine grid of the state space: a state is expanded only if no state
of an earlier or the same layer fell in its grid cell (the dynamics are time-invariant, so an earlier
arrival in a cell dominates a later one up to the cell's size). The path it returns is a real
trajectory, replayed through ``env_step`` to check its return, so the found number of steps is
*achievable* (an upper bound on the optimal steps, a lower bound on the optimal return); the grid
may prune a state whose descendants are faster (the bound may be a step short of the optimum).
:func:`exact_optimum_convergence` reruns it on finer grids: once the result no longer changes the
search is taken as near-exact. With the velocity penalty, the best of a slow arrival (0 at the goal)
and a fast one (-100 at the goal) is returned.
"""

from dataclasses import dataclass
from itertools import product
from typing import Mapping, Sequence

import numpy as np
import pandas as pd
from numba import njit
from omegaconf import OmegaConf

from plasticrl.config import compose
from plasticrl.kernels.envs import build_task
from plasticrl.kernels.envs.core import MOUNTAIN_CAR, env_step
from plasticrl.kernels.envs.mountain_car import MAX_POS, MAX_SPEED, MIN_POS, N_ACT, START_V, START_X, VP_PENALTY
from plasticrl.errors import require
from plasticrl.sarsa.agent import run_sarsa

LEVELS = (("easy", 0.0), ("medium", 0.5), ("hard", 1.0))
DOMAINS = ("mountain_car", "mountain_car_vp")
GRAVITY_SCALE = 0.005

#: The sweep and simulation budget of :func:`sarsa_best` (8 settings x 10 trials x 300 episodes per
#: cell; the whole table takes about 1.5 minutes on 2 cores).
DEFAULT_BUDGET = {
    "trials": 10,
    "episodes": 300,
    "alpha": (0.2, 0.5),
    "lambda_": (0.5, 0.9),
    "tilings": (12, 20),
    "epsilon": (0.0,),
    "traces": ("accumulating",),
}
TINY_BUDGET = {"trials": 1, "episodes": 3, "alpha": (0.2,), "lambda_": (0.9,), "tilings": (12,),
               "epsilon": (0.0,), "traces": ("accumulating",)}


@dataclass(frozen=True)
class Optimum:
    """Result of :func:`exact_optimum`."""

    ret: float  # best return
    steps: int  # steps of the best episode (== max_steps when the goal is not reached)
    actions: np.ndarray  # int64 action sequence that achieves ``ret`` (replayed and checked)
    penalised: bool  # the best episode pays the velocity penalty at the goal
    grid: int  # cells per state dimension of the duplicate detection


@njit(cache=True)
def _expand(xs, vs, params, visited, grid, goal_info):
    """One BFS layer. Returns the new layer ``(xs, vs, parent, action)``; records in ``goal_info`` the
    first (parent, action) reaching the goal with reward 0 (``[0:2]``) and with the penalty (``[2:4]``)."""
    n = xs.shape[0]
    n_act = int(params[N_ACT])
    lo_x, hi_x = params[MIN_POS], params[MAX_POS]
    vmax = params[MAX_SPEED]
    nx = np.empty(n * n_act)
    nv = np.empty(n * n_act)
    par = np.empty(n * n_act, dtype=np.int64)
    act = np.empty(n * n_act, dtype=np.int64)
    state = np.zeros(4)
    m = 0
    for i in range(n):
        for a in range(n_act):
            state[0] = xs[i]
            state[1] = vs[i]
            r, done = env_step(MOUNTAIN_CAR, state, a, params)
            if done:
                k = 0 if r == 0.0 else 2
                if goal_info[k] < 0:
                    goal_info[k] = i
                    goal_info[k + 1] = a
                continue
            ix = int((state[0] - lo_x) / (hi_x - lo_x) * grid)
            iv = int((state[1] + vmax) / (2.0 * vmax) * grid)
            ix = min(max(ix, 0), grid - 1)
            iv = min(max(iv, 0), grid - 1)
            c = ix * grid + iv
            if visited[c]:
                continue
            visited[c] = True
            nx[m] = state[0]
            nv[m] = state[1]
            par[m] = i
            act[m] = a
            m += 1
    return nx[:m].copy(), nv[:m].copy(), par[:m].copy(), act[:m].copy()


@njit(cache=True)
def _mark(xs, vs, params, visited, grid):
    lo_x, hi_x, vmax = params[MIN_POS], params[MAX_POS], params[MAX_SPEED]
    for i in range(xs.shape[0]):
        ix = min(max(int((xs[i] - lo_x) / (hi_x - lo_x) * grid), 0), grid - 1)
        iv = min(max(int((vs[i] + vmax) / (2.0 * vmax) * grid), 0), grid - 1)
        visited[ix * grid + iv] = True


def _path(parents, actions, layer, idx, last_action):
    """Actions from the start to state ``idx`` of ``layer``, then ``last_action``."""
    seq = [last_action]
    while layer > 0:
        seq.append(int(actions[layer][idx]))
        idx = int(parents[layer][idx])
        layer -= 1
    return np.array(seq[::-1], dtype=np.int64)


def replay(params: np.ndarray, actions: Sequence[int], max_steps: int = 1000):
    """Run ``actions`` from the start state through the engine: ``(return, steps, terminal)``."""
    state = np.zeros(4)
    state[0], state[1] = params[START_X], params[START_V]
    total, t, done = 0.0, 0, False
    for a in actions:
        r, done = env_step(MOUNTAIN_CAR, state, int(a), params)
        total += r
        t += 1
        if done or t >= max_steps:
            break
    return total, t, bool(done)


def exact_optimum(params: np.ndarray, max_steps: int = 1000, grid: int = 2000) -> Optimum:
    """Optimal return from the start state of mountain car with physics ``params`` (one row of
    ``Task.levels``), by breadth-first search with grid duplicate detection (module docstring)."""
    params = np.ascontiguousarray(params, dtype=np.float64)
    require(int(grid) >= 2, "table1.grid", f"must be an integer >= 2, got {grid!r}")
    require(int(max_steps) >= 1, "table1.max_steps", f"must be an integer >= 1, got {max_steps!r}")
    grid = int(grid)
    visited = np.zeros(grid * grid, dtype=np.bool_)
    xs = np.array([params[START_X]])
    vs = np.array([params[START_V]])
    _mark(xs, vs, params, visited, grid)
    parents = [np.zeros(1, dtype=np.int64)]
    actions = [np.zeros(1, dtype=np.int64)]
    best = None  # (return, steps, layer, idx, action, penalised)
    for t in range(1, int(max_steps) + 1):  # layer t-1 -> t: the t-th step
        goal = np.full(4, -1, dtype=np.int64)
        nxs, nvs, par, act = _expand(xs, vs, params, visited, grid, goal)
        for k, penal in ((0, False), (2, True)):
            if goal[k] >= 0:
                ret = -(t - 1) + (float(params[VP_PENALTY]) if penal else 0.0)
                if best is None or ret > best[0]:
                    best = (ret, t, t - 1, int(goal[k]), int(goal[k + 1]), penal)
        if best is not None and (not best[5] or -(t - 1) <= best[0]):
            break  # a slow arrival found, or no later slow arrival can beat the penalised one
        if nxs.shape[0] == 0:
            break
        xs, vs = nxs, nvs
        parents.append(par)
        actions.append(act)
    if best is None:  # goal never reached within the cap
        return Optimum(-float(max_steps), int(max_steps), np.zeros(0, dtype=np.int64), False, grid)
    ret, steps, layer, idx, a, penal = best
    seq = _path(parents, actions, layer, idx, a)
    r_check, t_check, done = replay(params, seq, max_steps)
    assert done and t_check == steps and r_check == ret, (r_check, t_check, done, ret, steps)
    return Optimum(float(ret), int(steps), seq, bool(penal), grid)


def exact_optimum_convergence(params: np.ndarray, grids=(250, 500, 1000, 2000, 4000), max_steps: int = 1000):
    """``{grid: Optimum}`` on successively finer grids (to check the search has converged)."""
    return {g: exact_optimum(params, max_steps, g) for g in grids}


def level_task(domain: str, p: float, observability: str = "full", conf_dir=None):
    """The stationary task of Table 1: ``domain``'s config with gravity ``0.005 * p``."""
    require(domain in DOMAINS, "table1.domain", f"must be one of {list(DOMAINS)}, got {domain!r}")
    cfg = compose([f"task={domain}", f"task.physics.gravity={GRAVITY_SCALE * float(p)!r}", "task.schedule=null"], conf_dir)
    return build_task(cfg.task, observability), cfg


def _grid(budget: Mapping):
    keys = ("alpha", "lambda_", "tilings", "epsilon", "traces")
    return [dict(zip(keys, combo)) for combo in product(*(list(budget[k]) for k in keys))]


def sarsa_best(domain: str, p: float, budget: Mapping = DEFAULT_BUDGET, seed: int = 0, conf_dir=None):
    """Best return over all episodes, trials and swept settings of SARSA(lambda) with full state:
    ``(best_return, settings_of_best)``. The sweep varies ``budget``'s lists around the task's Table 3
    settings (``sarsa.full``)."""
    budget = {**DEFAULT_BUDGET, **dict(budget)}
    task, cfg = level_task(domain, p, "full", conf_dir)
    base = dict(OmegaConf.to_container(cfg.sarsa.full, resolve=True))
    best, best_s = -np.inf, None
    for i, over in enumerate(_grid(budget)):
        s = {**base, **over}
        returns, _ = run_sarsa(task, s, int(budget["trials"]), int(budget["episodes"]), seed + i)
        m = float(returns.max())
        if m > best:
            best, best_s = m, s
    return best, best_s


def table1(budget: Mapping = DEFAULT_BUDGET, grid: int = 2000, seed: int = 0, conf_dir=None) -> pd.DataFrame:
    """Table 1: one row per (domain, level) with columns ``domain, level, p, sarsa_best, exact_optimum``
    (then ``exact_steps`` and ``sarsa_settings``, the sweep point of the best return).
    ``budget``: keys of :data:`DEFAULT_BUDGET` (``trials``, ``episodes`` and the swept lists);
    :data:`TINY_BUDGET` runs in seconds."""
    rows = []
    for domain in DOMAINS:
        for level, p in LEVELS:
            task, _ = level_task(domain, p, "full", conf_dir)
            opt = exact_optimum(task.levels[0], task.max_steps, grid)
            best, s = sarsa_best(domain, p, budget, seed, conf_dir)
            rows.append({
                "domain": domain, "level": level, "p": p, "sarsa_best": best, "exact_optimum": opt.ret,
                "exact_steps": opt.steps,
                "sarsa_settings": ", ".join(f"{k}={s[k]}" for k in ("alpha", "lambda_", "tilings", "epsilon", "traces")),
            })
    return pd.DataFrame(rows)
