"""From a composed config to results: validation, the testing phase, the tables.

Everything here runs once per job; the per-step work is all in the kernels. :func:`prepare` checks the
whole config and builds the arrays before anything is written, so a bad setting never leaves a
partial run directory behind.
"""

import math
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from .envs import Task, build_task
from .errors import ConfigError, require
from .io import load_rule, online_frame, write_parquet
from .simulate import RuleSettings, Simulator

AGENTS = ("rule", "evolve", "sarsa", "reproduce")


def config_int(cfg: DictConfig, key: str, low: int = 1) -> int:
    v = OmegaConf.select(cfg, key)
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
        raise ConfigError(key, f"must be an integer >= {low}, got {v!r}")
    return int(v)


def rule_settings(cfg: DictConfig) -> RuleSettings:
    r, p = cfg.rule, cfg.policy
    return RuleSettings(  # validates every field (ConfigError naming the key)
        form=r.form, window=r.window, state_reset=str(r.state_reset), recurrent_pre=str(r.recurrent_pre),
        argmax=str(p.argmax), order_major=str(p.order), bias_position=str(p.bias_position),
        reset_policy_state=bool(p.reset_state), init_weight=float(p.init_weight), output=str(p.output),
    )


@dataclass
class TestSpec:
    """The testing phase of Section 3.4: ``trials`` RL trials of ``episodes`` episodes."""

    trials: int
    episodes: int
    last: int
    seed: int
    progress: bool


def test_spec(cfg: DictConfig) -> TestSpec:
    trials = config_int(cfg, "evaluation.trials")
    episodes = config_int(cfg, "evaluation.episodes")
    last = config_int(cfg, "evaluation.last")
    seed = config_int(cfg, "seed", 0)
    return TestSpec(trials, episodes, min(last, episodes), seed, bool(cfg.evaluation.progress))


def paper_weights(cfg: DictConfig, rule: RuleSettings) -> np.ndarray:
    w = cfg.task.get("paper_rule")
    if w is None:
        raise ConfigError("agent.weights", f"task {cfg.task.name!r} has no published rule (Table 4 covers mountain_car, acrobot, cart_pole, ns_mountain_car); give a rule file")
    require(rule.form == 3, "rule", f"the paper's Table 4 rules are Eq. 3 rules; use rule=eq3 with agent.weights=paper, got form {rule.form}")
    return np.asarray(list(w), dtype=np.float64)


def rule_weights(cfg: DictConfig, rule: RuleSettings) -> tuple[np.ndarray, str]:
    """The rule to test and its agent label: Table 4's (``paper``) or a saved rule file."""
    src = cfg.agent.weights
    require(isinstance(src, str) and src != "", "agent.weights", f"must be 'paper' or the path of a saved rule file, got {src!r}")
    if src == "paper":
        w, label = paper_weights(cfg, rule), "rule_paper"
    else:
        w, label = load_rule(src, rule.form, rule.window), "rule_file"
    return w, str(cfg.agent.label or label)


class Progress:
    """A one-line progress display on stderr (silent unless enabled)."""

    def __init__(self, what: str, total: int, enabled: bool = True):
        self.what, self.total, self.enabled = what, total, enabled and total > 0
        self.t0 = self.shown = time.perf_counter()

    def update(self, done: int, extra: str = "") -> None:
        now = time.perf_counter()
        if not self.enabled or (done < self.total and now - self.shown < 1.0):
            return
        self.shown = now
        el = now - self.t0
        eta = el / done * (self.total - done) if done else math.nan
        end = "\n" if done >= self.total else ""
        sys.stderr.write(f"\r{self.what} {done}/{self.total}  {el:7.1f} s  ETA {eta:7.1f} s  {extra}".rstrip() + " " * 4 + end)
        sys.stderr.flush()


def run_test_phase(sim: Simulator, weights: np.ndarray, spec: TestSpec, label: str, chunk: int | None = None,
                   scratch: Path | None = None) -> pd.DataFrame:
    """Test one rule for ``spec.trials`` trials, in chunks of trials so that progress can be shown.

    Trial ``k`` always draws from stream ``k`` of ``spec.seed``: chunking changes nothing. With
    ``scratch``, each finished chunk is saved there and a rerun starts after the chunks it finds (long
    cart-pole tests resume too); the caller removes ``scratch`` once the whole table is written.
    """
    import numba

    chunk = chunk or max(1, numba.get_num_threads())
    w = np.asarray(weights, dtype=np.float64)[None, :]
    frames = []
    prog = Progress(f"testing {label} on {sim.task.name}: trials", spec.trials, spec.progress)
    for start in range(0, spec.trials, chunk):
        n = min(chunk, spec.trials - start)
        saved = scratch / f"{label}_trials_{start}_{n}.parquet" if scratch is not None else None
        if saved is not None and saved.exists():
            frames.append(pd.read_parquet(saved))
            continue
        ro = sim.run(w, n, spec.episodes, spec.seed, first_trial=start)
        frames.append(online_frame(label, sim.task.name, ro.returns[0], ro.steps[0], first_trial=start))
        if saved is not None:
            write_parquet(frames[-1], saved)
        prog.update(start + n)
    df = pd.concat(frames, ignore_index=True)
    for col in ("agent", "task"):
        df[col] = df[col].astype("category")
    return df


def summary_line(df: pd.DataFrame, task: str, agent: str, last: int, paper_column: str | None) -> str:
    from .report.tables import per_trial_means

    ours = float(per_trial_means(df, last)["mean_return"].mean())
    line = f"{agent} on {task}: mean return over the last {last} episodes = {ours:.1f}"
    if paper_column:
        from .report.paper import TABLE2

        paper = TABLE2.get(task, {}).get(paper_column)
        if paper is not None:
            line += f"   (paper, Table 2 {paper_column}: {paper:g})"
    return line


@dataclass
class Job:
    """A validated job: ``run(run_dir)`` does the work and returns the lines to print."""

    agent: str
    task: Task
    run: Callable[[Path], list[str]]


def prepare(cfg: DictConfig) -> Job:
    """Validate ``cfg`` completely and return the job; raises :class:`ConfigError`."""
    try:
        OmegaConf.resolve(cfg)
    except Exception as err:  # omegaconf interpolation errors are multi-line; keep the first line
        raise ConfigError("config", str(err).splitlines()[0]) from None
    agent = cfg.agent.name
    require(agent in AGENTS, "agent", f"must be one of {list(AGENTS)}, got {agent!r}")
    if cfg.threads is not None:
        config_int(cfg, "threads")
    task = build_task(cfg.task, str(cfg.observability))
    if agent == "rule":
        rule = rule_settings(cfg)
        weights, label = rule_weights(cfg, rule)
        spec = test_spec(cfg)
        sim = Simulator(task, rule)

        def run(out: Path) -> list[str]:
            df = run_test_phase(sim, weights, spec, label, scratch=out / ".partial")
            write_parquet(df, out / "online.parquet")
            shutil.rmtree(out / ".partial", ignore_errors=True)
            col = "rule_final" if label == "rule_paper" else None
            return [summary_line(df, task.name, label, spec.last, col), f"wrote {out / 'online.parquet'}"]

        return Job(agent, task, run)
    if agent == "sarsa":
        from .baseline import prepare_sarsa

        return Job(agent, task, prepare_sarsa(cfg, task, test_spec(cfg)))
    if agent == "reproduce":
        from .reproduce import prepare_reproduce

        return Job(agent, task, prepare_reproduce(cfg, task, rule_settings(cfg), test_spec(cfg)))
    from .evolution import prepare_evolution

    return Job(agent, task, prepare_evolution(cfg, task, rule_settings(cfg), test_spec(cfg)))


def set_threads(cfg: DictConfig) -> None:
    if cfg.threads is not None:
        import numba

        numba.set_num_threads(min(int(cfg.threads), numba.config.NUMBA_NUM_THREADS))
