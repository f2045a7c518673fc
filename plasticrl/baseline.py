"""``agent=sarsa``: the SARSA(lambda) baseline's testing phase from a composed config."""

from pathlib import Path
from typing import Callable

from omegaconf import DictConfig, OmegaConf

from .envs import Task
from .io import online_frame, write_parquet

SARSA_LABEL = {"full": "sarsa_full", "partial": "sarsa_partial"}


def sarsa_online(task: Task, settings, spec, memory: int, label: str):
    """Test SARSA(lambda) for ``spec.trials`` trials of ``spec.episodes``; an online table."""
    from .experiment import Progress
    from .sarsa import run_sarsa

    prog = Progress(f"testing {label} on {task.name}: trials", spec.trials, spec.progress)
    returns, steps = run_sarsa(task, settings, spec.trials, spec.episodes, spec.seed, memory=memory)
    prog.update(spec.trials)
    return online_frame(label, task.name, returns, steps)


def prepare_sarsa(cfg: DictConfig, task: Task, spec) -> Callable[[Path], list[str]]:
    from .experiment import config_int, summary_line
    from .sarsa import SarsaSettings

    settings = SarsaSettings.from_mapping(OmegaConf.to_container(cfg.agent.settings, resolve=True))
    memory = config_int(cfg, "agent.memory")
    label = SARSA_LABEL[str(cfg.observability)]

    def run(out: Path) -> list[str]:
        df = sarsa_online(task, settings, spec, memory, label)
        write_parquet(df, out / "online.parquet")
        return [summary_line(df, task.name, label, spec.last, label), f"wrote {out / 'online.parquet'}"]

    return run
