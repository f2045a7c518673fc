"""Where the configs live and how to compose them: the one door from Hydra's YAML to a config object.

The configs ship inside the package (``plasticrl/conf``, package data), so a wheel works from any
directory; the checkout's top-level ``conf`` is a link to the same folder. Users add their own config
groups or options with Hydra's search path: ``plasticrl --config-dir my_conf ...`` on the command line,
or ``compose(..., config_dir="my_conf")`` here, where ``my_conf/task/my_task.yaml`` then becomes
``task=my_task``.
"""

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from plasticrl.errors import ConfigError

CONF_DIR = str(Path(__file__).resolve().parent / "conf")
GROUPS = ("task", "agent", "optimizer", "rule", "experiment", "reading")
#: Groups chosen by the task's name in the defaults list (``sarsa: ${task}``); a command line may name one too.
SPECIALISING = ("sarsa", "reproduction")



def register_schemas() -> None:
    """The structured configs behind ``conf/optimizer/*.yaml`` (each optimizer's keys defined once)."""
    from hydra.core.config_store import ConfigStore

    from plasticrl.optim.settings import SETTINGS

    cs = ConfigStore.instance()
    for name, cls in SETTINGS.items():
        cs.store(group="optimizer", name=f"{name}_schema", node=cls)


register_schemas()

if not OmegaConf.has_resolver("dirname"):
    OmegaConf.register_new_resolver("dirname", lambda s: s.replace("/", "_") if s else "default")


def compose(overrides=(), config_dir: str | None = None) -> DictConfig:
    """The composed config for Hydra-style ``overrides`` (``["task=acrobot", "seed=3"]``).

    ``config_dir``: an extra folder of config groups searched before the package's own; task family
    modules (``task.family: my_family``) are found there or in the folder holding it.
    """
    from hydra import compose as hydra_compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    overrides = list(overrides)
    if config_dir is not None:
        from plasticrl.kernels.envs.family import add_search_dir

        add_search_dir(config_dir)  # a task family module beside the user's configs (plasticrl.kernels.envs.family)
        overrides.append(f"hydra.searchpath=[file://{Path(config_dir).resolve()}]")
    running = GlobalHydra.instance()
    outer = running.hydra if running.is_initialized() else None  # called from inside a Hydra app (a job)
    if outer is not None:
        running.clear()
    try:
        with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
            return hydra_compose("config", overrides=overrides)
    finally:
        if outer is not None:
            GlobalHydra.instance().initialize(outer)


def options(group: str, config_dir: str | None = None) -> list[str]:
    """The choices of a config group (the YAML files in ``conf/<group>/``, and in ``config_dir``)."""
    dirs = [Path(CONF_DIR)] + ([Path(config_dir)] if config_dir else [])
    return sorted({p.stem for d in dirs for p in (d / group).glob("*.yaml")})


def reading_overlay(name: str, key: str = "reading", config_dir: str | None = None) -> DictConfig:
    """What ``+reading=<name>`` adds to a config, as a config to merge (its defaults list, then itself).

    For the reproduction's per-task profile, applied to an already composed config. ``key`` names the
    setting in errors."""
    allowed = options("reading", config_dir)
    if name not in allowed:
        raise ConfigError(key, f"unknown reading {name!r}; allowed: {', '.join(allowed)}")
    dirs = ([Path(config_dir)] if config_dir else []) + [Path(CONF_DIR)]
    path = next(d / "reading" / f"{name}.yaml" for d in dirs if (d / "reading" / f"{name}.yaml").exists())
    node = OmegaConf.load(path)
    parts = [reading_overlay(str(d), key, config_dir) for d in node.pop("defaults", [])]
    return OmegaConf.merge(*parts, node) if parts else node


def config_int(cfg: DictConfig, key: str, low: int = 1) -> int:
    """``cfg[key]`` as an integer ``>= low``, or a :class:`ConfigError` naming the key."""
    v = OmegaConf.select(cfg, key)
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
        raise ConfigError(key, f"must be an integer >= {low}, got {v!r}")
    return int(v)


# ---------------------------------------------------------------------------------------------------------------------
# A run's settings, read from the composed config, with the packaged YAML as the one source of their defaults.
#
# A config composed by the CLI or compose() holds every key of conf/config.yaml. One that does not (a primary config of
# one's own, --config-name; a config saved by an older version; one built by hand) gets the packaged conf/config.yaml's
# value for a key it lacks, read from that YAML: no default is written twice, once in YAML and once in code.
# Interpolations of a default (evolution.validation.episodes: ${evaluation.episodes}) resolve against the config it
# completes. EvaluationSettings is the test phase's engine choice, read and checked once (evaluation_settings).
# ---------------------------------------------------------------------------------------------------------------------
_ABSENT = object()


@lru_cache(maxsize=1)
def package_defaults() -> DictConfig:
    """``conf/config.yaml``'s own values (neither its defaults list nor Hydra's node), read-only."""
    node = OmegaConf.load(Path(CONF_DIR) / "config.yaml")
    for key in ("defaults", "hydra"):
        node.pop(key, None)
    OmegaConf.set_readonly(node, True)
    return node


def setting(cfg, key: str):
    """``cfg``'s value at the dotted ``key``; where ``cfg`` has no such key, the packaged ``conf/config.yaml``'s
    (resolved against ``cfg``); None where neither has it."""
    value = OmegaConf.select(cfg, key, default=_ABSENT, throw_on_missing=False)
    if value is not _ABSENT:
        return value
    if OmegaConf.select(package_defaults(), key, default=_ABSENT, throw_on_missing=False) is _ABSENT:
        return None
    return OmegaConf.select(OmegaConf.merge(package_defaults(), cfg), key, default=None)


def flag(value, key: str) -> bool:
    """``value`` if it is a bool, else a :class:`ConfigError` naming ``key``."""
    if not isinstance(value, bool):
        raise ConfigError(key, f"must be true or false, got {value!r}")
    return value


@dataclass(frozen=True)
class EvaluationSettings:
    """How trials are simulated off task=gym (``evaluation.memo``, ``evaluation.kernel``, ``evaluation.math``)."""

    memo: bool
    kernel: str
    math: str


def evaluation_settings(cfg) -> EvaluationSettings:
    """``cfg.evaluation``'s engine keys, checked (one-line errors naming the key); kernel and math are checked
    against their choices by :class:`~plasticrl.engine.simulate.Simulator`."""
    return EvaluationSettings(flag(setting(cfg, "evaluation.memo"), "evaluation.memo"),
                              str(setting(cfg, "evaluation.kernel")), str(setting(cfg, "evaluation.math")))
