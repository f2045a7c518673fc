"""``agent=transfer`` (``+experiment=transfer``): the transfer matrix, every rule tested on every task.

Section 5 expects the task-specific rules "will most probably not perform well" on other domains, and
Section 1 names transferring learning rules between domains as the aim. An Eq. 3 rule (Section 2.2)
has 6 weights whatever the task, so one rule can drive every task's policy. This agent runs Section
3.4's testing phase for each (rule, test task) pair: ``evaluation.trials`` RL trials of each task's own
length (1000 episodes, last 200; NS mountain car 3000, last 500; ``evaluation.episodes`` /
``evaluation.last`` set them for every task), and puts the Table 2 measure of every cell on one scale,
:mod:`plasticrl.analysis.scale` (0 = the task's Gen 0 level of Table 2, 1 = its best known level).

Rules: each task's ``rule_final`` from a reproduction or evolution run (``transfer.rules.<task>``,
default ``<transfer.rules_dir>/<task>/evolve/rule_final.json``); a missing file is a one-line error
naming it, or with ``transfer.missing=table4`` Table 4's rule of that task (``rule_source=table4``).
``transfer.extra`` adds more rules (a general rule, say) as rows.

Writes ``transfer.parquet`` (one row per rule and test task: ``rule_task``, ``rule_source``,
``test_task``, ``seed``, ``run``, the test budget, ``mean_return``, ``std_return`` over trials,
``normalised`` and its ``floor`` / ``ceiling``), ``transfer_online.parquet`` (every episode; not
named ``online.parquet`` so the reproduction report never pools it with Table 2's agents),
``transfer.png`` (the heatmap) and ``report.md`` (:mod:`plasticrl.report.general`).

The multi-task machinery shared with :mod:`.general` lives here: each task's composed config
(:func:`task_config`), its capped task and test length (:func:`task_setups`), testing a set of rules
on a set of tasks (:func:`test_on_tasks`) and the matrix of per-cell means (:func:`matrix`).
"""

import json
import shutil
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from plasticrl.config import compose, config_int
from plasticrl.kernels.envs import Task, build_task
from plasticrl.errors import require
from plasticrl.runtime.io import load_rule, write_parquet, write_text
from plasticrl.analysis.scale import NORMALISED_TASKS, bounds
from plasticrl.kernels.rule import RuleSettings
from plasticrl.engine.simulate import Simulator
from plasticrl.analysis.stats import per_trial_means
from plasticrl.jobs.common import Job, Result, TestSpec, rule_settings, run_test_phase
from plasticrl.jobs.identity import run_id
from plasticrl.jobs.rule import paper_weights

MISSING = ("error", "table4")
#: Columns of transfer.parquet (and of general.parquet, which adds ``trained`` and ``holdout``).
MATRIX_COLUMNS = ("rule_task", "rule_source", "test_task", "seed", "run", "trials", "episodes", "last", "max_steps",
                  "mean_return", "std_return", "normalised", "floor", "ceiling")


@lru_cache(maxsize=None)
def _composed(name: str) -> DictConfig:
    return compose([f"task={name}"])


def task_config(name: str) -> DictConfig:
    """The composed config of ``task=<name>`` (its task node, Section 3.5 fitness, Section 3.4 test
    length); composed once per process (works inside a running Hydra job, see :func:`plasticrl.config.compose`)."""
    return _composed(name).copy()


def optional_int(cfg: DictConfig, key: str, low: int = 1) -> int | None:
    """``cfg[key]`` as an integer ``>= low``, or None when the key is null."""
    return None if OmegaConf.select(cfg, key) is None else config_int(cfg, key, low)


def task_names(cfg: DictConfig, key: str) -> list[str]:
    """The list at ``key``: distinct tasks, each with a normalisation; else a ConfigError naming ``key``."""
    value = OmegaConf.select(cfg, key)
    names = OmegaConf.to_container(value, resolve=True) if OmegaConf.is_list(value) else value
    allowed = ", ".join(NORMALISED_TASKS)
    require(isinstance(names, list) and len(names) > 0, key, f"must be a non-empty list of tasks ({allowed}), got {names!r}")
    for n in names:
        require(n in NORMALISED_TASKS, key, f"unknown task {n!r}; allowed: {allowed}")
    require(len(set(names)) == len(names), key, f"lists a task twice: {names}")
    return [str(n) for n in names]


def capped_task(name: str, observability: str, max_steps: int | None) -> Task:
    """Task ``name`` as its config builds it, episodes capped at ``min(task.max_steps, max_steps)``."""
    tcfg = task_config(name)
    if max_steps is not None:
        tcfg.task.max_steps = min(int(tcfg.task.max_steps), int(max_steps))
    return build_task(tcfg.task, observability)


@dataclass
class TaskSetup:
    """One test task: the capped task, its simulator and its Section 3.4 test (budget and seed)."""

    name: str
    task: Task
    sim: Simulator
    spec: TestSpec

    @property
    def bounds(self) -> tuple[float, float]:
        return bounds(self.name, self.task.max_steps)


def task_setups(cfg: DictConfig, names: list[str], rule: RuleSettings, cap_key: str) -> dict[str, TaskSetup]:
    """Every test task of ``names``, validated: ``evaluation.trials`` trials for each; ``evaluation.episodes``
    / ``evaluation.last`` where set, else the task's own (conf/evaluation_task); episodes capped at ``cap_key``."""
    trials = config_int(cfg, "evaluation.trials")
    episodes = optional_int(cfg, "evaluation.episodes")
    last = optional_int(cfg, "evaluation.last")
    cap = optional_int(cfg, cap_key)
    seed = config_int(cfg, "seed", 0)
    run = run_id(cfg)
    out = {}
    for name in names:
        own = task_config(name).evaluation
        e = episodes if episodes is not None else int(own.episodes)
        n_last = last if last is not None else int(own.last)
        task = capped_task(name, str(cfg.observability), cap)
        bounds(name, task.max_steps, key=cap_key)  # a cart-pole cap at or under the floor leaves no scale
        spec = TestSpec(trials, e, min(n_last, e), seed, bool(cfg.evaluation.progress), run)
        out[name] = TaskSetup(name, task, Simulator(task, rule), spec)
    return out


def test_on_tasks(rules: dict[str, np.ndarray], setups: dict[str, TaskSetup], scratch: Path | None = None) -> pd.DataFrame:
    """Section 3.4's testing phase of every rule (label -> weights) on every task: one online table
    (``agent`` = the rule's label, ``task`` = the test task); with ``scratch`` finished chunks resume."""
    frames = []
    for name, s in setups.items():
        for label, w in rules.items():
            frames.append(run_test_phase(s.sim, w, s.spec, label, scratch=None if scratch is None else scratch / name))
    online = pd.concat([f.astype({c: str for c in ("agent", "task", "run")}) for f in frames], ignore_index=True)
    for c in ("agent", "task", "run"):
        online[c] = online[c].astype("category")
    return online


test_on_tasks.__test__ = False


def matrix(online: pd.DataFrame, setups: dict[str, TaskSetup], sources: dict[str, str]) -> pd.DataFrame:
    """One row per (rule, test task): the Table 2 measure (mean over trials of each trial's mean over
    its last ``spec.last`` episodes), its spread over trials, and the measure normalised."""
    rows = []
    for name, s in setups.items():
        here = online[online["task"].astype(str) == name]
        means = per_trial_means(here, s.spec.last)
        lo, hi = s.bounds
        for label in sources:
            m = means.loc[means["agent"].astype(str) == label, "mean_return"].to_numpy()
            mean = float(m.mean())
            rows.append(dict(rule_task=label, rule_source=sources[label], test_task=name, seed=s.spec.seed, run=s.spec.run,
                             trials=int(m.size), episodes=s.spec.episodes, last=s.spec.last, max_steps=int(s.task.max_steps),
                             mean_return=mean, std_return=float(m.std(ddof=1)) if m.size > 1 else 0.0,
                             normalised=(mean - lo) / (hi - lo), floor=lo, ceiling=hi))
    return pd.DataFrame(rows, columns=list(MATRIX_COLUMNS))


def matrix_lines(df: pd.DataFrame) -> list[str]:
    """The summary lines of a matrix: one per cell."""
    return [f"rule {r.rule_task} ({r.rule_source}) on {r.test_task}: mean return over the last {r.last} episodes = "
            f"{r.mean_return:.1f}, normalised {r.normalised:.3f}" for r in df.itertuples()]


def transfer_rules(cfg: DictConfig, rule: RuleSettings) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The rows of the matrix: ``label -> weights`` and ``label -> rule_source`` (a path, or ``table4``)."""
    t = cfg.transfer
    missing = t.missing
    require(missing in MISSING, "transfer.missing", f"must be one of {list(MISSING)}, got {missing!r}")
    given = OmegaConf.select(cfg, "transfer.rules")
    require(OmegaConf.is_dict(given), "transfer.rules", f"must map tasks to rule files, got {given!r}")
    weights, sources = {}, {}
    for name, path in OmegaConf.to_container(given, resolve=True).items():
        key = f"transfer.rules.{name}"
        require(name in NORMALISED_TASKS, key, f"unknown task {name!r}; allowed: {', '.join(NORMALISED_TASKS)}")
        if path is None:
            continue
        if not Path(str(path)).is_file():
            require(missing == "table4", key, f"no rule file at {str(path)!r}; run the reproduction, give the path, "
                                              f"or add transfer.missing=table4 for Table 4's rule")
            weights[name], sources[name] = paper_weights(name, rule), "table4"
        else:
            weights[name], sources[name] = load_rule(str(path), rule.form, rule.window, key=key), str(path)
    extra = OmegaConf.select(cfg, "transfer.extra") or {}
    require(OmegaConf.is_dict(extra) or extra == {}, "transfer.extra", f"must map labels to rule files, got {extra!r}")
    for label, path in (OmegaConf.to_container(extra, resolve=True) if OmegaConf.is_dict(extra) else {}).items():
        key = f"transfer.extra.{label}"
        require(label not in weights, key, f"label {label!r} is already a row of the matrix; choose another")
        weights[label], sources[label] = load_rule(str(path), rule.form, rule.window, key=key), str(path)
    require(len(weights) > 0, "transfer.rules", "no rule to test: every entry is null and transfer.extra is empty")
    return weights, sources


def prepare(cfg: DictConfig, task: Task) -> Job:
    """Validate the rules, the test tasks and the test budget; return the job that fills the matrix."""
    rule = rule_settings(cfg)
    names = task_names(cfg, "transfer.tasks")
    weights, sources = transfer_rules(cfg, rule)
    setups = task_setups(cfg, names, rule, "transfer.test_max_steps")

    def run(out: Path) -> Result:
        t0 = time.perf_counter()
        online = test_on_tasks(weights, setups, scratch=out / ".partial")
        write_parquet(online, out / "transfer_online.parquet")
        df = matrix(online, setups, sources)
        write_parquet(df, out / "transfer.parquet")
        shutil.rmtree(out / ".partial", ignore_errors=True)
        wall = time.perf_counter() - t0
        meta = run_meta(cfg, wall_s=wall)
        write_text(out / "run.json", json.dumps(meta, indent=2, default=str) + "\n")
        from plasticrl.report.general import write_transfer_report  # matplotlib only when a report is written

        report = write_transfer_report(out, df, meta)
        lines = matrix_lines(df) + [f"testing wall time {wall:.1f} s",
                                    f"wrote {out / 'transfer.parquet'}, transfer_online.parquet, {report}"]
        return Result(out, lines, online=online, rules=weights, timing={"test_s": wall})

    return Job("transfer", task, run)


def run_meta(cfg: DictConfig, **extra) -> dict:
    """What the report lists under "budget": the command's settings that shape the numbers."""
    meta = {"agent": str(cfg.agent.name), "seed": int(cfg.seed), "evaluation.trials": int(cfg.evaluation.trials),
            "evaluation.episodes": cfg.evaluation.episodes if cfg.evaluation.episodes is not None else "per task (1000; NS 3000)",
            "evaluation.last": cfg.evaluation.last if cfg.evaluation.last is not None else "per task (200; NS 500)",
            "rule": str(cfg.rule.name), "observability": str(cfg.observability), "run": run_id(cfg)}
    for node in ("transfer", "general"):
        if OmegaConf.select(cfg, node) is not None:
            meta[node] = OmegaConf.to_container(cfg[node], resolve=True)
    if str(cfg.agent.name) == "general":
        meta["optimizer"] = OmegaConf.to_container(cfg.optimizer, resolve=True)
        meta["evolution"] = OmegaConf.to_container(cfg.evolution, resolve=True)
    meta.update({k: (round(v, 1) if isinstance(v, float) else v) for k, v in extra.items()})
    return meta
