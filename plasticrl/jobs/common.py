"""What every agent shares: the job and its result, the testing phase of Section 3.4, summary lines."""

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from plasticrl.config import config_int, evaluation_settings, flag
from plasticrl.kernels.envs import Task
from plasticrl.errors import ConfigError, as_number
from plasticrl.runtime.io import online_frame, read_table, write_parquet, write_text
from plasticrl.analysis.paper import TABLE2
from plasticrl.runtime.progress import Progress
from plasticrl.kernels.rule import RuleSettings
from plasticrl.engine.simulate import Simulator
from plasticrl.analysis.stats import per_trial_means
from plasticrl.jobs import identity
from plasticrl.jobs.identity import run_id, task_fingerprint


@dataclass
class Result:
    """What a job leaves: the lines to print, and the tables and rules it wrote (also on disk)."""

    run_dir: Path
    lines: list[str] = field(default_factory=list)
    online: pd.DataFrame | None = None
    evolution: pd.DataFrame | None = None
    rules: dict[str, np.ndarray] = field(default_factory=dict)
    timing: dict[str, float] = field(default_factory=dict)  # e.g. train_s, kernel_s (evolve)


@dataclass
class Job:
    """A validated job: ``run(run_dir)`` does the work and returns its :class:`Result`."""

    agent: str
    task: Task
    run: Callable[[Path], Result]


def rule_settings(cfg: DictConfig) -> RuleSettings:
    """``cfg.rule`` and ``cfg.policy`` as :class:`RuleSettings` (validated, errors naming the key)."""
    r, p = cfg.rule, cfg.policy
    return RuleSettings(
        form=r.form, window=r.window, state_reset=str(r.state_reset), recurrent_pre=str(r.recurrent_pre),
        argmax=str(p.argmax), order_major=str(p.order), bias_position=str(p.bias_position),
        reset_policy_state=flag(p.reset_state, "policy.reset_state"), init_weight=as_number(p.init_weight, "policy.init_weight"),
        output=str(p.output),
        update=str(r.get("update", "async")),  # an own rule config without the key: the paper's async update
        modulation=str(r.get("modulation", "none")), normalise=str(r.get("normalise", "none")),
    )


def genome_size(task, rule: RuleSettings) -> int:
    """The length of ``rule``'s weight vector on ``task``'s policy (a deep policy's: :meth:`GymTask.genome_size`)."""
    size = getattr(task, "genome_size", None)
    return int(size(rule)) if size is not None else rule.size(task.n_synapses)


@dataclass
class TestSpec:
    """The testing phase of Section 3.4: ``trials`` RL trials of ``episodes`` episodes."""

    __test__ = False  # not a pytest class

    trials: int
    episodes: int
    last: int
    seed: int
    progress: bool
    run: str = ""  # the run's id (run_id), written into every row


def test_spec(cfg: DictConfig) -> TestSpec:
    trials = config_int(cfg, "evaluation.trials")
    episodes = config_int(cfg, "evaluation.episodes")
    last = config_int(cfg, "evaluation.last")
    seed = config_int(cfg, "seed", 0)
    progress = flag(cfg.evaluation.progress, "evaluation.progress")
    return TestSpec(trials, episodes, min(last, episodes), seed, progress, run_id(cfg))


test_spec.__test__ = False


def make_simulator(cfg: DictConfig, task: Task, rule: RuleSettings | None = None) -> Simulator:
    """The simulator of a job: ``cfg``'s rule and reading on ``task``, branch memoisation per
    ``evaluation.memo``, the trial kernel per ``evaluation.kernel``; on a gymnasium task (``task=gym``) the
    :class:`~plasticrl.gym.task.GymSimulator` (neither key is read there)."""
    if getattr(task, "family", None) == "gym":
        from plasticrl.gym.task import GymSimulator

        if getattr(task, "deep", None) is not None:  # hidden layers, random starts, a Box action: the deep kernel
            from plasticrl.gym.deep import DeepSimulator

            return DeepSimulator(task, rule or rule_settings(cfg))
        return GymSimulator(task, rule or rule_settings(cfg))
    ev = evaluation_settings(cfg)
    return Simulator(task, rule or rule_settings(cfg), memo=ev.memo, kernel=ev.kernel, math=ev.math)


#: The file in a test phase's scratch folder that names the settings its chunks of one agent were made with.
CHUNKS_KEY = "{label}_chunks.json"


def _claim_scratch(scratch: Path, label: str, key: list) -> None:
    """Make ``scratch`` hold chunks of ``label`` made with these settings only: chunks made with others are
    refused (one line), never mixed in. Chunks from before the key file are taken as they are."""
    digest = identity.digest(key)
    path = scratch / CHUNKS_KEY.format(label=label)
    if path.exists():
        try:
            recorded = json.loads(path.read_text()).get("key")
        except (ValueError, AttributeError, OSError):
            recorded = None
        if recorded != digest:
            raise ConfigError("hydra.run.dir", f"{scratch} holds test chunks made with other settings (or an unreadable "
                                               f"{path.name}); remove that folder to test again from the start")
        return
    write_text(path, json.dumps({"key": digest}) + "\n")  # atomically; makes the folder


def run_in_chunks(label: str, task, spec: "TestSpec", chunk: int, trials: Callable, scratch: Path | None = None,
                  key: list | None = None) -> pd.DataFrame:
    """The online table of ``spec.trials`` trials, ``trials(start, n) -> (returns[n, E], steps[n, E])``
    called on chunks of ``chunk`` trials, with progress. ``trials`` must make trial ``k`` the same whatever
    the chunk (its own random stream). With ``scratch``, each finished chunk is saved there and a rerun
    starts after the chunks it finds; ``key`` (the settings the numbers depend on) is recorded beside them
    and a folder made with another key is refused."""
    if scratch is not None:
        # trial k's numbers depend on these, not on the number of trials or the chunking (a chunk's file names its trials)
        _claim_scratch(scratch, label, [label, task_fingerprint(task), int(spec.episodes), int(spec.seed), *(key or [])])
    frames = []
    prog = Progress(f"testing {label} on {task.name}: trials", spec.trials, spec.progress)
    for start in range(0, spec.trials, chunk):
        n = min(chunk, spec.trials - start)
        saved = scratch / f"{label}_trials_{start}_{n}.parquet" if scratch is not None else None
        if saved is not None and saved.exists():
            frames.append(read_table(saved))
            continue
        returns, steps = trials(start, n)
        frames.append(online_frame(label, task.name, returns, steps, first_trial=start, seed=spec.seed, run=spec.run))
        if saved is not None:
            write_parquet(frames[-1], saved)
        prog.update(start + n)
    df = pd.concat(frames, ignore_index=True)
    for col in ("agent", "task", "run"):
        df[col] = df[col].astype("category")
    return df


def run_test_phase(sim: Simulator, weights: np.ndarray, spec: TestSpec, label: str, chunk: int | None = None,
                   scratch: Path | None = None) -> pd.DataFrame:
    """Test one rule for ``spec.trials`` trials, in chunks of trials so that progress can be shown.

    Trial ``k`` always draws from stream ``k`` of ``spec.seed``: chunking changes nothing. With
    ``scratch``, each finished chunk is saved there and a rerun starts after the chunks it finds (long
    cart-pole tests resume too); the caller removes ``scratch`` once the whole table is written. With
    branch memoisation (``sim.memo``) the default chunk is every trial: a branch is simulated once per
    chunk, so one chunk does the least work.
    """
    import numba

    chunk = chunk or (spec.trials if sim.memo else max(1, numba.get_num_threads()))
    w = np.asarray(weights, dtype=np.float64)[None, :]
    key = [repr(sim.rule), str(getattr(sim, "math", "")), hashlib.sha256(w.tobytes()).hexdigest()]  # beside the task's

    def trials(start, n):
        ro = sim.run(w, n, spec.episodes, spec.seed, first_trial=start)
        return ro.returns[0], ro.steps[0]

    return run_in_chunks(label, sim.task, spec, chunk, trials, scratch, key)


run_test_phase.__test__ = False


def branch_summary(df: pd.DataFrame, last: int) -> str:
    """The tested rule's distinct tie-break branches (trials with identical rows) and each one's mean
    return over the last ``last`` episodes: ``3 branches: -67.0 / -67.0 / -113.3, 1/3 each``."""
    groups: dict[bytes, list] = {}
    for trial, rows in df.sort_values(["trial", "episode"]).groupby("trial", sort=True):
        key = rows["return"].to_numpy().tobytes() + rows["steps"].to_numpy().tobytes()
        groups.setdefault(key, []).append(float(rows["return"].to_numpy()[-last:].mean()))
    n = sum(len(g) for g in groups.values())
    order = sorted(groups.values(), key=lambda g: (-len(g), -g[0]))
    means = " / ".join(f"{g[0]:.1f}" for g in order)
    if len(order) == 1:
        return f"1 branch: {means}"
    shares = {len(g) for g in order}
    share = f"1/{len(order)} each" if len(shares) == 1 else ", ".join(f"{len(g)}/{n}" for g in order)
    return f"{len(order)} branches: {means}, {share}"


def summary_line(df: pd.DataFrame, task: str, agent: str, last: int, paper_column: str | None) -> str:
    """``<agent> on <task>: mean return over the last N episodes = ...`` with Table 2's value and the
    rule's branches beside it."""
    ours = float(per_trial_means(df, last)["mean_return"].mean())
    line = f"{agent} on {task}: mean return over the last {last} episodes = {ours:.1f}"
    if paper_column:
        paper = TABLE2.get(task, {}).get(paper_column)
        if paper is not None:
            line += f"   (paper, Table 2 {paper_column}: {paper:g})"
    if not agent.startswith("sarsa"):
        line += f"   [{branch_summary(df, last)}]"
    return line
