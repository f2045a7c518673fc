"""``agent=sarsa``: the SARSA(lambda) baseline's testing phase (Section 3.2, Table 3 in ``conf/sarsa/``)."""

import shutil
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from plasticrl.config import config_int
from plasticrl.kernels.envs import Task
from plasticrl.runtime.io import write_parquet
from plasticrl.sarsa import SarsaSettings, run_sarsa
from plasticrl.jobs.common import Job, Result, TestSpec, run_in_chunks, summary_line, test_spec

SARSA_LABEL = {"full": "sarsa_full", "partial": "sarsa_partial"}


def sarsa_online(task: Task, settings: SarsaSettings, spec: TestSpec, memory: int, label: str,
                 scratch: Path | None = None):
    """Test SARSA(lambda) for ``spec.trials`` trials of ``spec.episodes``; an online table.

    Trials run in chunks of one per numba thread, with progress; with ``scratch`` each finished chunk is
    saved there and a rerun starts after them (cart pole's 30 x 1000 episodes at the 100,000-step cap
    take hours). The caller removes ``scratch`` once the table is written."""
    import numba

    settings = SarsaSettings.from_mapping(settings)

    def trials(start, n):
        return run_sarsa(task, settings, n, spec.episodes, spec.seed, memory=memory, first_trial=start)

    return run_in_chunks(label, task, spec, max(1, numba.get_num_threads()), trials, scratch,
                         key=[repr(settings), int(memory)])


def prepare(cfg: DictConfig, task: Task) -> Job:
    spec = test_spec(cfg)
    settings = SarsaSettings.from_mapping(OmegaConf.to_container(cfg.agent.settings, resolve=True))
    memory = config_int(cfg, "agent.memory")
    label = SARSA_LABEL[str(cfg.observability)]

    def run(out: Path) -> Result:
        df = sarsa_online(task, settings, spec, memory, label, scratch=out / ".partial")
        write_parquet(df, out / "online.parquet")
        shutil.rmtree(out / ".partial", ignore_errors=True)
        lines = [summary_line(df, task.name, label, spec.last, label), f"wrote {out / 'online.parquet'}"]
        return Result(out, lines, online=df)

    return Job("sarsa", task, run)
