"""The Python API: the same jobs as the ``plasticrl`` command, without a shell.

Every function composes the same Hydra config as the command line (``plasticrl.config.compose``), so
any override the CLI takes works here: keyword arguments name config keys, with ``__`` for the dots
(``optimizer__population=50`` is ``optimizer.population=50``; ``observability="full"``; group choices
such as ``rule="eq2"`` too). Bad settings raise :class:`plasticrl.errors.ConfigError` naming the key.

    >>> import plasticrl
    >>> run = plasticrl.evolve("mountain_car", trials=1, generations=3, optimizer__population=12,
    ...                        evaluation__trials=2, evaluation__episodes=20, progress=False)
    >>> run.evolution.columns[:4].tolist(), sorted(run.rules)
    (['task', 'trial', 'generation', 'best'], ['rule_final', 'rule_gen0'])
    >>> df = plasticrl.test_rule("paper", "acrobot", trials=2, episodes=5, progress=False)

Fitness is maximised everywhere.
"""

import tempfile
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from plasticrl.jobs.common import Result, TestSpec, make_simulator, rule_settings, run_test_phase
from plasticrl.jobs.identity import digest_text, run_id
from plasticrl.config import compose
from plasticrl.kernels.envs import Task, build_task
from plasticrl.jobs.experiment import prepare, set_threads
from plasticrl.runtime.lock import run_lock
from plasticrl.runtime.provenance import invocation

__all__ = ["compose_job", "evolve", "make_task", "override_strings", "run_config", "test_rule"]


def _value(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ",".join(_value(x) for x in v) + "]"
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def override_strings(overrides: Mapping[str, Any] | Iterable[str] | None = None, **kwargs) -> list[str]:
    """Hydra override strings from a mapping (``{"task.max_steps": 500}``), strings, and keywords
    (``task__max_steps=500``); keyword names use ``__`` for dots."""
    out: list[str] = []
    if isinstance(overrides, Mapping):
        out += [f"{k}={_value(v)}" for k, v in overrides.items()]
    elif overrides is not None:
        out += [str(o) for o in overrides]
    out += [f"{k.replace('__', '.')}={_value(v)}" for k, v in kwargs.items()]
    return out


def compose_job(overrides: Mapping[str, Any] | Iterable[str] | None = None, config_dir: str | None = None, **kwargs) -> DictConfig:
    """The composed (not yet validated) config of a job, as ``plasticrl <overrides>`` would compose it."""
    return compose(override_strings(overrides, **kwargs), config_dir)


def run_config(cfg: DictConfig, run_dir: str | Path, job=None) -> Result:
    """Validate ``cfg`` (every key, before anything is written), then run its job in ``run_dir``.

    The ``plasticrl`` command calls this with Hydra's run directory, and with the ``job`` its check of the
    command line already prepared from an equal config (so a config is validated once per process). The job holds
    the directory's lock (:mod:`plasticrl.runtime.lock`) while it runs: a second run in the same directory is
    refused. Each run appends its line to the directory's ``provenance.jsonl``
    (:func:`plasticrl.runtime.provenance.invocation`).
    """
    job = prepare(cfg) if job is None else job
    set_threads(cfg)
    out = Path(run_dir)
    out.mkdir(parents=True, exist_ok=True)
    with run_lock(out), invocation(out, threads=cfg.threads):
        return job.run(out)


def make_task(name: str, observability: str = "partial", config_dir: str | None = None, **overrides) -> Task:
    """The task ``name`` (``mountain_car``, ``mountain_car_vp``, ``ns_mountain_car``, ``acrobot``,
    ``cart_pole``, ``gym`` with ``id=...``, or a task of ``config_dir``: ``make_task("pendulum",
    config_dir="examples/families/conf")``) as the kernels see it; ``overrides`` are keys of the task config
    (``max_steps=500``, ``physics__n_actions=2``)."""
    cfg = compose_job([f"task={name}"], config_dir, **{f"task__{k}": v for k, v in overrides.items()})
    if name == "gym":  # with the policy's shape (a Box env runs on the deep policy): as the CLI builds it
        from plasticrl.jobs.experiment import make_any_task

        return make_any_task(cfg)
    return build_task(cfg.task, observability)


def evolve(task: str, optimizer: str | None = None, rule: str = "eq3", seed: int = 0, trials: int | None = None,
           generations: int | None = None, progress: bool = True, run_dir: str | Path | None = None, **overrides) -> Result:
    """The paper's protocol on ``task``: evolve, then test the best rules of generation 0 and the last.

    ``trials`` / ``generations``: ``evolution.trials`` / ``evolution.generations`` (the paper's 10 /
    100 when ``None``); ``optimizer``: ``cosyne`` or ``cma_cosyne`` (``None``: the paper's choice for
    the task). With ``run_dir`` the tables, rules and checkpoint stay there (and a rerun resumes);
    without, they are written to a temporary folder that is removed afterwards. Returns a
    :class:`~plasticrl.jobs.common.Result`: ``.evolution`` and ``.online`` DataFrames, ``.rules``
    (``rule_gen0``, ``rule_final`` weight vectors), ``.lines`` (the summary).
    """
    ov = [f"task={task}", "agent=evolve", f"rule={rule}", f"seed={seed}", f"evaluation.progress={_value(progress)}"]
    if optimizer is not None:
        ov.append(f"optimizer={optimizer}")
    if trials is not None:
        ov.append(f"evolution.trials={trials}")
    if generations is not None:
        ov.append(f"evolution.generations={generations}")
    cfg = compose_job(ov + override_strings(**overrides))
    if run_dir is not None:
        return run_config(cfg, run_dir)
    with tempfile.TemporaryDirectory(prefix="plasticrl-") as tmp:
        return run_config(cfg, tmp)


def test_rule(weights, task: str, trials: int = 30, episodes: int = 1000, seed: int = 0, last: int | None = None,
              progress: bool = True, label: str = "rule", **overrides) -> pd.DataFrame:
    """Section 3.4's testing phase of one rule: the ``online.parquet`` table (one row per trial and episode).

    ``weights``: the rule's weight vector, ``"paper"`` (Table 4's rule for ``task``), a published rule
    (``"zoo:mountain_car/default/s0"``) or the path of a saved rule file; ``overrides`` choose the reading (``rule="eq2"``, ``policy__output="onehot"``, ...).
    """
    from plasticrl.jobs.rule import paper_weights
    from plasticrl.runtime.io import load_rule

    cfg = compose_job([f"task={task}"] + override_strings(**overrides))
    from plasticrl.jobs.experiment import make_any_task

    tk = make_any_task(cfg)
    rule = rule_settings(cfg)
    if isinstance(weights, (str, Path)):
        from plasticrl.zoo import resolve

        w = paper_weights(tk.name, rule) if str(weights) == "paper" else load_rule(str(resolve(str(weights))), rule.form,
                                                                                   rule.window, n_synapses=tk.n_synapses)
    else:
        w = np.asarray(weights, dtype=np.float64)
    cfg.seed, cfg.evaluation.trials, cfg.evaluation.episodes = int(seed), int(trials), int(episodes)
    run = digest_text(run_id(cfg) + w.tobytes().hex(), 12)  # the config and the weights
    spec = TestSpec(int(trials), int(episodes), min(int(last or cfg.evaluation.last), int(episodes)), int(seed), bool(progress), run)
    return run_test_phase(make_simulator(cfg, tk, rule), w, spec, label)


test_rule.__test__ = False  # not a pytest test when imported into a test module
