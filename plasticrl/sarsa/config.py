"""Load a task config (``conf/task/<name>.yaml``) outside Hydra, for Table 1, benchmarks and tests.

A task file may start with a Hydra ``defaults`` list naming other task files of the same group and
``_self_`` (e.g. ``mountain_car_vp.yaml``: ``[mountain_car, _self_]``); they are merged in that order,
as Hydra would compose them.
"""

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from ..errors import ConfigError

CONF_DIR = Path(__file__).resolve().parents[2] / "conf"


def load_task_config(name: str, conf_dir=None) -> DictConfig:
    """The composed task config ``name`` (``defaults`` resolved, the ``defaults`` key removed)."""
    task_dir = Path(conf_dir) / "task" if conf_dir is not None else CONF_DIR / "task"
    path = task_dir / f"{name}.yaml"
    if not path.is_file():
        raise ConfigError("task", f"no task config {str(path)!r}")
    raw = OmegaConf.load(path)
    defaults = list(raw.pop("defaults", None) or ["_self_"])
    if "_self_" not in defaults:
        defaults.append("_self_")
    merged = OmegaConf.create({})
    for entry in defaults:
        if entry == "_self_":
            merged = OmegaConf.merge(merged, raw)
        else:
            merged = OmegaConf.merge(merged, load_task_config(str(entry), conf_dir))
    return merged
