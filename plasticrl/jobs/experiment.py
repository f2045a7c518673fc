"""From a composed config to a validated job: the registry of agents and the checks they share.

:func:`prepare` checks the whole config and builds the arrays before anything is written, so a bad
setting never leaves a partial run directory behind. Every agent (:mod:`plasticrl.jobs`) exposes
``prepare(cfg, task) -> Job``; this module only dispatches on ``agent.name``.
"""

from importlib import import_module

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import ConfigAttributeError, ConfigKeyError

from plasticrl.jobs.common import Job
from plasticrl.config import config_int
from plasticrl.kernels.envs import build_task
from plasticrl.errors import ConfigError, require

#: agent name -> the module that prepares its job
AGENTS = {
    "rule": "plasticrl.jobs.rule",
    "evolve": "plasticrl.jobs.evolve",
    "sarsa": "plasticrl.jobs.sarsa",
    "reproduce": "plasticrl.jobs.reproduce",
    "transfer": "plasticrl.jobs.transfer",
    "general": "plasticrl.jobs.general",
}


def prepare(cfg: DictConfig) -> Job:
    """Validate ``cfg`` completely and return the job; raises :class:`ConfigError`."""
    from plasticrl.gym.task import check_gym_agent, is_gym_task

    if is_gym_task(cfg.get("task")):  # before resolving: other agents' nodes (sarsa: ${task}) do not resolve on task=gym
        check_gym_agent(OmegaConf.select(cfg, "agent.name"))
    try:
        OmegaConf.resolve(cfg)
    except Exception as err:  # omegaconf interpolation errors are multi-line; keep the first line
        raise ConfigError(getattr(err, "full_key", None) or "config", str(err).splitlines()[0]) from None
    try:
        agent = cfg.agent.name
        require(agent in AGENTS, "agent", f"must be one of {list(AGENTS)}, got {agent!r}")
        if cfg.threads is not None:
            config_int(cfg, "threads")
        task = make_any_task(cfg)
        return import_module(AGENTS[agent]).prepare(cfg, task)
    except (ConfigAttributeError, ConfigKeyError) as err:  # a node deleted (~key) or replaced by a scalar
        key = err.full_key or "config"
        raise ConfigError(key, f"is required (it was deleted, or the node holding it was replaced by a value): "
                               f"{str(err).splitlines()[0]}") from None


def make_any_task(cfg: DictConfig):
    """``cfg.task`` as a task: one of our families (:func:`~plasticrl.kernels.envs.build_task`), or a gymnasium env
    (``task=gym``: :func:`~plasticrl.gym.task.build_gym_task`, after the checks of the rest of the job)."""
    from plasticrl.gym.task import build_gym_task, check_gym_job, is_gym_task

    from plasticrl.gym.deep import check_fused, deep_settings
    from plasticrl.jobs.common import rule_settings

    rule = rule_settings(cfg)
    if is_gym_task(cfg.task):
        check_gym_job(cfg)
        return build_gym_task(cfg.task, deep_settings(cfg, rule))
    check_fused(cfg, rule)
    return build_task(cfg.task, str(cfg.observability))


def set_threads(cfg: DictConfig) -> None:
    if cfg.threads is not None:
        import numba

        numba.set_num_threads(min(int(cfg.threads), numba.config.NUMBA_NUM_THREADS))
