"""The paper's tasks as plain arrays for the kernels.

A task is a *family* of jitted dynamics (``mountain_car``, ``acrobot``, ``cart_pole``, or a module from
outside the package: :mod:`plasticrl.kernels.envs.family`) plus data: the physics constants (``params``, one row
per difficulty level), the level schedule, which variables the agent observes and how they are scaled.
:func:`build_task` turns a task config (``conf/task/*.yaml``) into a :class:`Task`, validating every key
on the way.
"""

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from plasticrl.errors import ConfigError, as_number, require
from plasticrl.kernels.envs import core
from plasticrl.kernels.envs.family import FamilyHandle, load_family, obs_names

OBSERVABILITIES = ("partial", "full")


@dataclass(frozen=True)
class Task:
    """Everything a kernel needs to run one task, as arrays and scalars."""

    name: str
    family: str  # task.family: a built-in name or a module path
    family_id: Any  # the kernels' family: an int (built-in) or a FamilyHandle
    n_actions: int
    state_names: tuple
    obs_idx: np.ndarray  # int64 indices of observed state variables
    obs_center: np.ndarray  # float64, per state variable
    obs_half: np.ndarray  # float64, per state variable
    levels: np.ndarray  # float64 [L, n_params]: physics per difficulty level
    level_values: np.ndarray  # float64 [L]: the difficulty p of each level (NaN when stationary)
    block: int  # episodes per level before the schedule moves on
    max_steps: int
    reward_scale: float
    obs_names: tuple = ()  # the observable variables (obs_idx indexes these): the state's, or the family's OBS_NAMES

    @property
    def obs_dim(self) -> int:
        return int(self.obs_idx.shape[0])

    @property
    def n_synapses(self) -> int:
        """The policy's synapses: ``n_actions`` outputs times ``obs_dim + 1 + n_actions`` inputs (Section 2.1)."""
        return int(self.n_actions) * (self.obs_dim + 1 + int(self.n_actions))

    @property
    def params(self) -> core.TaskParams:
        """The kernels' view of this task (one flat, read-only tuple of arrays and scalars)."""
        fam = self.family_id if isinstance(self.family_id, FamilyHandle) else int(self.family_id)
        return core.TaskParams(fam, self.levels, int(self.block), int(self.max_steps), self.obs_idx,
                               self.obs_center, self.obs_half, int(self.n_actions), float(self.reward_scale))

    def level_of_episode(self, n_episodes: int) -> np.ndarray:
        """Difficulty p of each of the first ``n_episodes`` episodes."""
        ep = np.arange(n_episodes)
        return self.level_values[(ep // self.block) % self.levels.shape[0]]


def _get(cfg: Mapping, key: str, prefix: str):
    if key not in cfg or cfg[key] is None:
        raise ConfigError(f"{prefix}.{key}", "is required")
    return cfg[key]


def _section(cfg: Mapping, key: str, prefix: str) -> Mapping:
    """``cfg[key]``, which must be a mapping of keys."""
    v = _get(cfg, key, prefix)
    require(isinstance(v, Mapping), f"{prefix}.{key}", f"must be a mapping of keys, got {v!r}")
    return v


def _list(cfg: Mapping, key: str, prefix: str) -> list:
    """``cfg[key]``, which must be a list."""
    v = _get(cfg, key, prefix)
    require(isinstance(v, Sequence) and not isinstance(v, str), f"{prefix}.{key}", f"must be a list, got {v!r}")
    return list(v)


def build_task(cfg: Mapping[str, Any], observability: str = "partial") -> Task:
    """Build a :class:`Task` from a task config mapping (``cfg.task``)."""
    require(observability in OBSERVABILITIES, "observability", f"must be one of {list(OBSERVABILITIES)}, got {observability!r}")
    name = str(_get(cfg, "name", "task"))
    family = _get(cfg, "family", "task")
    family_id, module = load_family(family)

    require(isinstance(cfg, Mapping), "task", f"must be a task config (a mapping of keys), got {cfg!r}")
    physics = dict(_section(cfg, "physics", "task"))
    unknown = sorted(set(physics) - set(module.PARAM_NAMES))
    require(not unknown, f"task.physics.{unknown[0] if unknown else ''}", f"unknown constant; allowed: {list(module.PARAM_NAMES)}")
    missing = [k for k in module.PARAM_NAMES if k not in physics]
    require(not missing, f"task.physics.{missing[0] if missing else ''}", "is required")
    for key, allowed in getattr(module, "CHOICES", {}).items():
        require(as_number(physics[key], f"task.physics.{key}") in allowed, f"task.physics.{key}", f"must be one of {list(allowed)}, got {physics[key]}")
    n_actions = as_number(physics["n_actions"], "task.physics.n_actions", low=2, integer=True)
    base = np.array([as_number(physics[k], f"task.physics.{k}") for k in module.PARAM_NAMES], dtype=np.float64)

    max_steps = as_number(_get(cfg, "max_steps", "task"), "task.max_steps", low=1, integer=True)
    reward_scale = as_number(cfg.get("reward_scale", 1.0), "task.reward_scale", low=0, above=True)

    obs = _section(cfg, "observation", "task")
    names = obs_names(module)
    center = np.asarray([as_number(v, "task.observation.center") for v in _list(obs, "center", "task.observation")], dtype=np.float64)
    half = np.asarray([as_number(v, "task.observation.half_range") for v in _list(obs, "half_range", "task.observation")], dtype=np.float64)
    require(center.shape == (len(names),), "task.observation.center", f"must have {len(names)} values ({list(names)})")
    require(half.shape == (len(names),) and bool(np.all(half > 0)), "task.observation.half_range", f"must be {len(names)} positive values ({list(names)})")
    if observability == "full":
        observed = list(names)
    else:
        observed = _list(obs, "partial", "task.observation")
        bad = [v for v in observed if not isinstance(v, str) or v not in names]
        require(not bad, "task.observation.partial", f"unknown variable {bad[0] if bad else ''!r}; allowed: {list(names)}")
    obs_idx = np.array([names.index(v) for v in observed], dtype=np.int64)

    levels, level_values, block = base[None, :].copy(), np.array([np.nan]), 1
    sched = cfg.get("schedule")
    if sched:
        sched = _section(cfg, "schedule", "task")
        param = str(_get(sched, "parameter", "task.schedule"))
        require(param in module.PARAM_NAMES, "task.schedule.parameter", f"must be one of {list(module.PARAM_NAMES)}, got {param!r}")
        values = [as_number(v, "task.schedule.levels") for v in _list(sched, "levels", "task.schedule")]
        require(len(values) >= 1 and all(0.0 <= v <= 1.0 for v in values), "task.schedule.levels", f"must be a non-empty list of difficulties in [0, 1], got {values}")
        block = as_number(_get(sched, "block", "task.schedule"), "task.schedule.block", low=1, integer=True)
        scale = as_number(_get(sched, "scale", "task.schedule"), "task.schedule.scale")
        levels = np.repeat(base[None, :], len(values), axis=0)
        levels[:, module.PARAM_NAMES.index(param)] = scale * np.asarray(values)
        level_values = np.asarray(values, dtype=np.float64)

    if isinstance(family_id, FamilyHandle):  # an outside family: does it compile as the kernels need it?
        core.check_compiles(family_id, family, levels, obs_idx, center, half)
    return Task(
        name=name,
        family=family,
        family_id=family_id,
        n_actions=n_actions,
        state_names=tuple(module.STATE_NAMES),
        obs_idx=obs_idx,
        obs_center=center,
        obs_half=half,
        levels=np.ascontiguousarray(levels),
        level_values=level_values,
        block=block,
        max_steps=max_steps,
        reward_scale=reward_scale,
        obs_names=tuple(names),
    )


def with_schedule(cfg: Mapping[str, Any], observability: str, levels, block: int) -> Task:
    """The task of config ``cfg`` with its difficulty schedule replaced by ``levels`` in blocks of
    ``block`` episodes (Figure 2B's generalisation test of the NS task)."""
    from omegaconf import OmegaConf

    tcfg = OmegaConf.to_container(cfg, resolve=True) if OmegaConf.is_config(cfg) else dict(cfg)
    require(tcfg.get("schedule") is not None, "task.schedule", f"task {tcfg.get('name')!r} has no difficulty schedule to replace")
    tcfg["schedule"] = {**tcfg["schedule"], "levels": [float(v) for v in levels], "block": int(block)}
    return build_task(tcfg, observability)
