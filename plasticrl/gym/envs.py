"""The paper's tasks as gymnasium environments, stepping through the very kernels the trial loop runs.

:class:`PlasticEnv` wraps a :class:`plasticrl.kernels.envs.Task`: ``reset`` / ``step`` call the jitted
``env_reset`` / ``env_step`` / ``env_observe`` of :mod:`plasticrl.kernels.envs.core` (no second copy of the physics),
so an agent written against gymnasium sees exactly what :mod:`plasticrl.engine.simulate` sees: the fixed start
state, the scaled observation ``(s - center) / half_range`` of the observed variables, the raw reward
(not divided by ``reward_scale``), the task's step cap as ``truncated``, and the non-stationary
schedule ``params = levels[(episode // block) % L]``, which advances by one episode at every reset.

:func:`make_env` builds one from a task config name; :func:`register_envs` registers the five tasks as
``plasticrl/MountainCar-v0``, ``plasticrl/MountainCarVP-v0``, ``plasticrl/NSMountainCar-v0``,
``plasticrl/Acrobot-v0`` and ``plasticrl/CartPole-v0``::

    import gymnasium, plasticrl.gym.envs
    plasticrl.gym.envs.register_envs()
    env = gymnasium.make("plasticrl/Acrobot-v0", observability="full", max_steps=500)

gymnasium is an optional dependency: this module imports without it, :func:`register_envs` then does
nothing, and building an environment raises ``ImportError``. Hydra and the kernels are
imported only when an environment is built, so registering costs nothing but gymnasium's import.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError:  # the optional extra is not installed
    gymnasium = None
    spaces = None

if TYPE_CHECKING:
    from plasticrl.kernels.envs import Task
from plasticrl.errors import ConfigError

# gymnasium id -> task config name (conf/task/<name>.yaml)
ENV_IDS = {
    "plasticrl/MountainCar-v0": "mountain_car",
    "plasticrl/MountainCarVP-v0": "mountain_car_vp",
    "plasticrl/NSMountainCar-v0": "ns_mountain_car",
    "plasticrl/Acrobot-v0": "acrobot",
    "plasticrl/CartPole-v0": "cart_pole",
}
ENTRY_POINT = "plasticrl.gym.envs:make_env"


def state_bounds(task: Task) -> tuple[np.ndarray, np.ndarray]:
    """Bounds ``(low, high)`` of every state variable the task's kernels can produce, over all levels.

    * mountain car: the step clips ``v`` to ``+-max_speed`` and ``x`` to ``[min_position, max_position]``
      (and only zeroes ``v``); the start state may lie outside those, so it joins the interval;
    * acrobot: both readings of the joint limits keep the angles in ``[-pi, pi]`` (wrapped, or stopped
      at the limit) and every integrator clips the velocities to ``+-max_vel1`` / ``+-max_vel2``; the
      start state is all zeros;
    * cart pole: unbounded. Nothing clips the velocities, and the failing step ends *past* the
      threshold by one step's motion, so neither ``x`` nor ``theta`` has a bound that holds for every
      physics a config may set (gymnasium's ``+-2 x threshold`` is a practical bound, not a true one).
    """
    from plasticrl.kernels.envs import acrobot, core, mountain_car

    lv = task.levels
    if task.family_id == core.MOUNTAIN_CAR:
        col = {k: lv[:, i] for i, k in enumerate(mountain_car.PARAM_NAMES)}
        x0, v0, vmax = col["start_position"], col["start_velocity"], np.abs(col["max_speed"])
        low = np.array([np.minimum(col["min_position"], x0).min(), np.minimum(-vmax, v0).min()])
        high = np.array([np.maximum(col["max_position"], x0).max(), np.maximum(vmax, v0).max()])
    elif task.family_id == core.ACROBOT:
        col = {k: lv[:, i] for i, k in enumerate(acrobot.PARAM_NAMES)}
        high = np.array([np.pi, np.pi, np.abs(col["max_vel1"]).max(), np.abs(col["max_vel2"]).max()])
        low = -high
    elif task.family_id == core.CART_POLE:
        high = np.full(len(task.state_names), np.inf)
        low = -high
    else:
        raise ConfigError("task.family", f"no state bounds known for family {task.family!r}")
    return low, high


def observation_bounds(task: Task) -> tuple[np.ndarray, np.ndarray]:
    """:func:`state_bounds` through ``observe``'s scaling, for the observed variables only.

    The same float operations as ``observe`` (``(s - center) / half`` with ``half > 0``) are monotone
    under IEEE rounding, so every observation lies within these bounds exactly, not just up to an ulp.
    A family from outside the package gives the bounds of its observables with ``bounds(col)``
    (:mod:`plasticrl.kernels.envs.family`); without it they are unbounded.
    """
    from plasticrl.kernels.envs.family import FamilyHandle

    if isinstance(task.family_id, FamilyHandle):
        module = task.family_id.module
        n = len(task.obs_names)
        if hasattr(module, "bounds"):
            col = {k: task.levels[:, i] for i, k in enumerate(module.PARAM_NAMES)}
            low, high = (np.asarray(b, dtype=np.float64) for b in module.bounds(col))
            if low.shape != (n,) or high.shape != (n,):
                raise ConfigError("task.family", f"{task.family}.bounds must give {n} lows and {n} highs ({list(task.obs_names)})")
        else:
            low, high = np.full(n, -np.inf), np.full(n, np.inf)
    else:
        low, high = state_bounds(task)
    i = task.obs_idx
    c, h = task.obs_center[i], task.obs_half[i]
    return (low[i] - c) / h, (high[i] - c) / h


def _require_gymnasium() -> None:
    if gymnasium is None:
        raise ImportError("plasticrl.gym.envs needs gymnasium: pip install gymnasium")


_EnvBase = gymnasium.Env if gymnasium is not None else object  # without gymnasium: importable, not usable


class PlasticEnv(_EnvBase):
    """A :class:`~plasticrl.kernels.envs.Task` as a gymnasium ``Env`` (see the module docstring).

    Deterministic: the start states are the paper's fixed ones, and nothing draws from ``np_random``.
    The schedule's episode counter moves on by one at every reset, the first reset being episode 0;
    ``reset(seed=...)`` starts a new trial (episode 0 again), so that a seeded reset is followed by the
    same episodes whatever ran before. ``reset(options=...)`` takes ``"episode"`` (an int >= 0: this
    episode's index, so its physics are ``levels[(episode // block) % L]``; the next reset is
    ``episode + 1``) and/or ``"level"`` (an index into ``task.levels``: this episode's physics, whatever
    the schedule says; the counter still moves on).

    ``info`` carries ``"state"`` (a copy of the physics state), ``"episode"`` (the episode's index in the
    schedule) and ``"level"`` (the difficulty ``p`` of its physics; ``None`` for the stationary tasks).
    ``step`` returns the raw reward of ``env_step`` (the rules see it divided by
    ``task.reward_scale``), ``terminated`` (the task's terminal state) and ``truncated`` (the task's
    ``max_steps`` reached without termination, as the trial loop's ``t >= max_steps``).
    """

    metadata = {"render_modes": []}

    def __init__(self, task: Task):
        _require_gymnasium()
        from plasticrl.kernels.envs import core

        self.task = task
        self._core = core  # the jitted kernels, imported here so that registering needs no numba
        self._state = np.zeros(core.MAX_STATE)
        self._n_state = len(task.state_names)
        low, high = observation_bounds(task)
        self.observation_space = spaces.Box(low=low, high=high, dtype=np.float64)
        self.action_space = spaces.Discrete(task.n_actions)
        self._next_episode = 0
        self._episode = -1
        self._level = 0
        self._physics = task.levels[0]  # this episode's row of ``levels``
        self._t = 0
        self._running = False  # True between reset and the end of the episode

    # -- what the agent sees -------------------------------------------------------------------
    def _observe(self) -> np.ndarray:
        t = self.task
        out = np.empty(t.obs_dim)  # fresh every step: the caller may keep the last one
        self._core.env_observe(t.family_id, self._state, t.obs_idx, t.obs_center, t.obs_half, out)
        return out

    def _info(self) -> dict[str, Any]:
        p = float(self.task.level_values[self._level])
        return {
            "state": self._state[: self._n_state].copy(),
            "episode": self._episode,
            "level": None if np.isnan(p) else p,  # not NaN: NaN != NaN fails gymnasium's determinism checks
        }

    # -- gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - {"episode", "level"})
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; allowed: 'episode', 'level'")
        n_levels = self.task.levels.shape[0]
        # a seeded reset starts a new trial, so that what follows it is reproducible (gymnasium's
        # contract, which check_env tests): the schedule restarts at episode 0
        episode = options.get("episode", 0 if seed is not None else self._next_episode)
        if int(episode) != episode or episode < 0:
            raise ValueError(f"options['episode'] must be an integer >= 0, got {episode!r}")
        level = options.get("level")
        if level is None:
            level = (int(episode) // self.task.block) % n_levels
        elif int(level) != level or not 0 <= level < n_levels:
            raise ValueError(f"options['level'] must be an index in [0, {n_levels}), got {level!r}")
        self._episode, self._level, self._next_episode = int(episode), int(level), int(episode) + 1
        self._physics = self.task.levels[self._level]
        self._t = 0
        self._core.env_reset(self.task.family_id, self._state, self._physics)
        self._running = True
        return self._observe(), self._info()

    def step(self, action):
        if not self._running:
            raise RuntimeError("the episode is over (or never began): call reset() first")
        a = int(action)
        if not 0 <= a < self.task.n_actions or a != action:
            raise ValueError(f"action must be an integer in [0, {self.task.n_actions}), got {action!r}")
        reward, terminal = self._core.env_step(self.task.family_id, self._state, a, self._physics)
        self._t += 1
        terminated = bool(terminal)
        truncated = not terminated and self._t >= self.task.max_steps
        self._running = not (terminated or truncated)
        return self._observe(), float(reward), terminated, truncated, self._info()


def make_env(
    name: str,
    observability: str = "partial",
    *,
    max_steps: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    config_dir: str | None = None,
) -> PlasticEnv:
    """A :class:`PlasticEnv` for the task config ``name`` (``conf/task/<name>.yaml``).

    ``observability``: ``"partial"`` (the paper's: velocities removed) or ``"full"``.
    ``max_steps``: the episode's step cap (``task.max_steps``; default the config's).
    ``overrides``: further task keys, dotted below ``task`` -> value, each passed to Hydra as
    ``task.<key>=<value>``: ``{"physics.force": 0.002, "schedule.block": 10}``.
    ``config_dir``: an extra config folder for user tasks (as :func:`plasticrl.config.compose`).
    Unknown keys fail in Hydra or in :func:`~plasticrl.kernels.envs.build_task`, as on the command line.
    """
    _require_gymnasium()  # before the (slow) compose
    from plasticrl.config import compose
    from plasticrl.kernels.envs import build_task

    items = dict(overrides or {})
    if max_steps is not None:
        items["max_steps"] = max_steps
    cfg = compose([f"task={name}"] + [f"task.{k}={v}" for k, v in items.items()], config_dir=config_dir)
    return PlasticEnv(build_task(cfg.task, observability))


def register_envs() -> None:
    """Register :data:`ENV_IDS` with gymnasium (idempotent; a no-op without gymnasium).

    ``gymnasium.make(id, observability=..., max_steps=..., overrides=...)`` passes its keywords on to
    :func:`make_env`. No ``max_episode_steps``: the task's own cap truncates (and stays in one place).
    """
    if gymnasium is None:
        return
    for env_id, name in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=ENTRY_POINT, kwargs={"name": name})
