"""``agent=rule``: Section 3.4's testing phase on given rule weights (Table 4's, or a saved rule file)."""

import shutil
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from plasticrl.kernels.envs import Task
from plasticrl.errors import ConfigError, require
from plasticrl.runtime.io import load_rule, write_parquet
from plasticrl.analysis.paper import TABLE4
from plasticrl.kernels.rule import RuleSettings
from plasticrl.jobs.common import (Job, Result, genome_size, make_simulator, rule_settings, run_test_phase, summary_line,
                                   test_spec)


def paper_weights(task_name: str, rule: RuleSettings) -> np.ndarray:
    """Table 4's rule for ``task_name`` (an Eq. 3 rule)."""
    w = TABLE4.get(task_name)
    if w is None:
        raise ConfigError("agent.weights", f"task {task_name!r} has no published rule (Table 4 covers {', '.join(TABLE4)}); give a rule file")
    require(rule.form == 3, "rule", f"the paper's Table 4 rules are Eq. 3 rules; use rule=eq3 with agent.weights=paper, got form {rule.form}")
    return np.asarray(w, dtype=np.float64)


def rule_weights(cfg: DictConfig, task: Task, rule: RuleSettings) -> tuple[np.ndarray, str]:
    """The rule to test and its agent label: Table 4's (``paper``) or a saved rule file."""
    src = cfg.agent.weights
    require(isinstance(src, str) and src != "", "agent.weights",
            f"must be 'paper', a published rule (zoo:<task>/<reading>/s<seed>) or the path of a saved rule file, got {src!r}")
    if src == "paper":
        w, label = paper_weights(task.name, rule), "rule_paper"
    else:
        from plasticrl.zoo import resolve

        w, label = load_rule(str(resolve(src)), rule.form, rule.window, n_synapses=task.n_synapses,
                             n_weights=genome_size(task, rule)), "rule_file"
    return w, str(cfg.agent.label or label)


def prepare(cfg: DictConfig, task: Task) -> Job:
    rule = rule_settings(cfg)
    weights, label = rule_weights(cfg, task, rule)
    spec = test_spec(cfg)
    sim = make_simulator(cfg, task, rule)

    def run(out: Path) -> Result:
        df = run_test_phase(sim, weights, spec, label, scratch=out / ".partial")
        write_parquet(df, out / "online.parquet")
        shutil.rmtree(out / ".partial", ignore_errors=True)
        col = "rule_final" if label == "rule_paper" else None
        lines = [summary_line(df, task.name, label, spec.last, col), f"wrote {out / 'online.parquet'}"]
        return Result(out, lines, online=df, rules={label: weights})

    return Job("rule", task, run)
