"""``agent=sarsa``: the SARSA(lambda) baseline's testing phase (Section 3.2, Table 3 in ``conf/sarsa/``)."""

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from ..config import config_int
from ..envs import Task
from ..io import online_frame, write_parquet
from ..progress import Progress
from ..sarsa import SarsaSettings, run_sarsa
from .common import Job, Result, TestSpec, summary_line, test_spec

SARSA_LABEL = {"full": "sarsa_full", "partial": "sarsa_partial"}


def sarsa_online(task: Task, settings: SarsaSettings, spec: TestSpec, memory: int, label: str):
    """Test SARSA(lambda) for ``spec.trials`` trials of ``spec.episodes``; an online table."""
    prog = Progress(f"testing {label} on {task.name}: trials", spec.trials, spec.progress)
    returns, steps = run_sarsa(task, settings, spec.trials, spec.episodes, spec.seed, memory=memory)
    prog.update(spec.trials)
    return online_frame(label, task.name, returns, steps, seed=spec.seed, run=spec.run)


def prepare(cfg: DictConfig, task: Task) -> Job:
    spec = test_spec(cfg)
    settings = SarsaSettings.from_mapping(OmegaConf.to_container(cfg.agent.settings, resolve=True))
    memory = config_int(cfg, "agent.memory")
    label = SARSA_LABEL[str(cfg.observability)]

    def run(out: Path) -> Result:
        df = sarsa_online(task, settings, spec, memory, label)
        write_parquet(df, out / "online.parquet")
        lines = [summary_line(df, task.name, label, spec.last, label), f"wrote {out / 'online.parquet'}"]
        return Result(out, lines, online=df)

    return Job("sarsa", task, run)
