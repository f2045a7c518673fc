"""``agent=general`` (``+experiment=general``): one rule evolved on several tasks at once.

Sections 1 and 5 of the paper aim at "general and robust learning rule mappings" and suggest
"methodologies where ... multiple domains are used during the fitness evaluation"; Section 5 expects
the task-specific rules to transfer badly. This agent runs that methodology with the paper's protocol
otherwise (Sections 3.3-3.5, :mod:`.evolve`): ``evolution.trials`` independent CoSyNe trials of
``evolution.generations`` generations, one population of Eq. 3 rules (6 weights whatever the task).

**Fitness (maximised)**: the mean over the training tasks of each task's *normalised* Section 3.5
fitness, :mod:`plasticrl.analysis.scale` (0 = the task's Gen 0 level of Table 2, 1 = its best known level).
Each task keeps its own Section 3.5 fitness (``task.fitness`` of its composed config: 1 trial x 10
episodes, last 3 for mountain car and acrobot; 5 x 10, last 3 for cart pole; 5 x 350, all, for NS
mountain car); ``general.fitness.<task>.*`` overrides one. Episodes are capped at
``general.train_max_steps`` while training (cart pole: 100k -> 2000 by default; its ceiling is then
the cap) and at ``general.test_max_steps`` while testing. ``general.fitness_floor`` optionally clips
each task's normalised fitness from below (mountain car's scale reaches -14.8 at -1000).

Leave-one-out: ``general.holdout=<task>`` trains on the other tasks of ``general.tasks`` and tests on
all of them, the held-out one included (``holdout`` column).

Selection and testing as in :mod:`.evolve`: the best rule of generation 0 over all trials
(``general_gen0``) and the best found (``general_final``), each tested on every task of
``general.tasks`` (Section 3.4's length per task, :func:`.transfer.task_setups`). Resume: the same
checkpoint as :mod:`.evolve` (``checkpoint.npz``, refused under other training settings).

Writes ``evolution.parquet`` (per generation; ``norm_<task>``: the task's normalised fitness of the
generation's best row), ``rule_gen0.json``, ``rule_final.json``, ``online.parquet`` (agents
``general_gen0`` / ``general_final``, one test run per task), ``general.parquet`` (the matrix rows of
:func:`.transfer.matrix` plus ``trained`` and ``holdout``), ``run.json`` and ``report.md``
(:mod:`plasticrl.report.general`; with ``general.compare=<transfer.parquet>`` the task-specific rules
stand beside the general one).
"""

import json
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from plasticrl.config import config_int
from plasticrl.kernels.envs import Task
from plasticrl.errors import ConfigError, require
from plasticrl.runtime.io import save_checkpoint, save_rule, with_run, write_parquet, write_text
from plasticrl.analysis.scale import bounds, normalise
from plasticrl.runtime.progress import Progress
from plasticrl.engine.simulate import Simulator
from plasticrl.jobs import evolve, identity
from plasticrl.jobs.common import Job, Result, rule_settings
from plasticrl.jobs.transfer import MATRIX_COLUMNS, capped_task, matrix, matrix_lines, optional_int, run_meta, task_config, task_names, task_setups, test_on_tasks

AGENT_LABELS = ("general_gen0", "general_final")
FITNESS_KEYS = ("trials", "episodes", "last")


class TaskFitness:
    """One training task: its Section 3.5 fitness (:class:`.evolve.Fitness`) on the normalised scale."""

    def __init__(self, name: str, fitness: evolve.Fitness, max_steps: int):
        self.name, self.fitness, self.max_steps = name, fitness, max_steps

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return normalise(self.name, self.fitness(X), self.max_steps)


class MultiTaskFitness:
    """The mean over tasks of each task's normalised fitness; every call draws fresh streams per task.

    ``history`` keeps every call's ``(fitness, per-task components)`` since the last :meth:`components`
    lookup, so the evolution table can show the components of a generation's best row whichever optimiser
    made the calls (CMA-CoSyNe makes 21 per generation and returns the best of each local search).
    """

    def __init__(self, parts: list[TaskFitness], clip: float | None):
        self.parts, self.clip = parts, clip
        self.history: list[tuple[np.ndarray, np.ndarray]] = []

    @property
    def calls(self) -> int:
        return self.parts[0].fitness.calls

    @calls.setter
    def calls(self, n: int) -> None:
        for p in self.parts:
            p.fitness.calls = n

    @property
    def kernel_s(self) -> float:
        return sum(p.fitness.kernel_s for p in self.parts)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        comps = np.stack([p(X) for p in self.parts], axis=1)
        if self.clip is not None:
            comps = np.maximum(comps, self.clip)
        f = comps.mean(axis=1)
        self.history.append((f, comps))
        return f

    def components(self, value: float) -> np.ndarray:
        """The per-task components of an evaluation that gave ``value`` (NaN if none did); clears the history."""
        found = np.full(len(self.parts), np.nan)
        for f, comps in self.history:
            hit = np.flatnonzero(f == value)
            if hit.size:
                found = comps[hit[0]]
                break
        self.history = []
        return found


def fitness_settings(cfg: DictConfig, name: str) -> dict[str, int]:
    """Task ``name``'s Section 3.5 fitness: its own ``task.fitness``, overridden by ``general.fitness.<name>``."""
    own = task_config(name).task.fitness
    out = {}
    for k in FITNESS_KEYS:
        key = f"general.fitness.{name}.{k}"
        given = optional_int(cfg, key) if OmegaConf.select(cfg, f"general.fitness.{name}") is not None else None
        out[k] = given if given is not None else int(own[k])
    require(out["last"] <= out["episodes"], f"general.fitness.{name}.last",
            f"must be <= the fitness episodes ({out['episodes']}), got {out['last']}")
    return out


def load_compare(path) -> pd.DataFrame | None:
    """The transfer matrix given in ``general.compare`` (a ``transfer.parquet``), or None."""
    if path is None:
        return None
    p = Path(str(path))
    require(p.is_file(), "general.compare", f"no transfer table at {str(p)!r}; give the transfer.parquet of a +experiment=transfer run, or null")
    try:
        df = pd.read_parquet(p)
    except Exception as err:  # not parquet
        raise ConfigError("general.compare", f"{str(p)!r} is not a parquet table ({type(err).__name__})") from None
    missing = [c for c in MATRIX_COLUMNS if c not in df.columns]
    require(not missing, "general.compare", f"{str(p)!r} is not a transfer table: missing column(s) {missing}")
    return df


def prepare(cfg: DictConfig, task: Task) -> Job:
    """Validate every training and test setting of every task; return the job (train, test, report)."""
    rule = rule_settings(cfg)
    names = task_names(cfg, "general.tasks")
    holdout = OmegaConf.select(cfg, "general.holdout")
    require(holdout is None or holdout in names, "general.holdout", f"must be null or one of general.tasks {names}, got {holdout!r}")
    train = [n for n in names if n != holdout]
    require(len(train) > 0, "general.holdout", "leaves no task to train on; general.tasks needs another task")
    train_cap = optional_int(cfg, "general.train_max_steps")
    clip = OmegaConf.select(cfg, "general.fitness_floor")
    require(clip is None or (isinstance(clip, (int, float)) and not isinstance(clip, bool) and np.isfinite(clip)),
            "general.fitness_floor", f"must be null or a number, got {clip!r}")
    fit_cfg = {n: fitness_settings(cfg, n) for n in train}
    train_tasks = {n: capped_task(n, str(cfg.observability), train_cap) for n in train}
    for n, t in train_tasks.items():
        bounds(n, t.max_steps, key="general.train_max_steps")
    setups = task_setups(cfg, names, rule, "general.test_max_steps")
    n_evo = config_int(cfg, "evolution.trials")
    n_gen = config_int(cfg, "evolution.generations")
    evolve.make_optimizer(cfg.optimizer, rule.n_weights, np.random.default_rng(0))  # validates optimizer.*
    require(cfg.evaluation.backend in ("local", "ray"), "evaluation.backend", f"must be 'local' or 'ray', got {cfg.evaluation.backend!r}")
    compare = load_compare(OmegaConf.select(cfg, "general.compare"))
    seed = int(cfg.seed)
    shaping = {"train": train, "fitness": fit_cfg, "max_steps": {n: t.max_steps for n, t in train_tasks.items()}, "clip": clip}
    chash = identity.digest_text(identity.config_hash(cfg) + json.dumps(shaping, sort_keys=True))
    label = "general" + (f" (held out: {holdout})" if holdout else "")

    def run(out: Path) -> Result:
        sims = {n: Simulator(t, rule) for n, t in train_tasks.items()}
        backends = {n: evolve.make_backend(cfg, s) for n, s in sims.items()}
        ckpt_path = out / evolve.CHECKPOINT
        state = evolve.resume_state(out, chash)
        t_start, kernel_s = time.perf_counter(), 0.0
        prog = Progress(f"evolving {cfg.optimizer.name} on {'+'.join(train)}: generations", n_evo * n_gen, bool(cfg.evaluation.progress))
        while state["trial"] < n_evo:
            k = state["trial"]
            opt = evolve.make_optimizer(cfg.optimizer, rule.n_weights, np.random.default_rng([seed, k]))
            if state["opt"] is not None:
                opt.load_state_dict(state["opt"])
            fit = MultiTaskFitness([TaskFitness(n, evolve.Fitness(backends[n], fit_cfg[n]["trials"], fit_cfg[n]["episodes"],
                                                                  fit_cfg[n]["last"], seed, k), train_tasks[n].max_steps)
                                    for n in train], clip)
            fit.calls = state["calls"]
            while opt.generation < n_gen:
                t0, e0 = time.perf_counter(), opt.evaluations
                f = opt.run_generation(fit)
                g = opt.generation - 1
                if g == 0:
                    state["gen0"].append((float(opt.best_f), opt.best_x.copy(), k))
                comps = fit.components(float(np.max(f)))
                wall = time.perf_counter() - t0
                state["rows"].append(dict(trial=k, generation=g, best=float(np.max(f)), mean=float(np.mean(f)), worst=float(np.min(f)),
                                          best_ever=float(opt.best_f), evaluations=int(opt.evaluations - e0), wall_s=wall,
                                          **{f"norm_{n}": float(c) for n, c in zip(train, comps)}))
                state["opt"], state["calls"] = opt.state_dict(), fit.calls
                save_checkpoint(ckpt_path, state, "evolution")
                prog.update(k * n_gen + opt.generation, f"trial {k + 1}/{n_evo}  best {np.max(f):7.3f}  ever {opt.best_f:7.3f}")
            kernel_s += fit.kernel_s
            state["best"].append((float(opt.best_f), opt.best_x.copy(), k))
            state["trial"], state["opt"], state["calls"] = k + 1, None, 0
            save_checkpoint(ckpt_path, state, "evolution")
        train_s = time.perf_counter() - t_start

        run_tag = next(iter(setups.values())).spec.run
        evo = pd.DataFrame(state["rows"])
        evo.insert(0, "task", pd.Categorical(["general"] * len(evo)))
        evo = with_run(evo, seed, run_tag)
        write_parquet(evo, out / "evolution.parquet")
        f0, x0, k0 = max(state["gen0"], key=lambda t: t[0])
        fF, xF, kF = max(state["best"], key=lambda t: t[0])
        meta = dict(tasks=train, holdout=holdout, optimizer=str(cfg.optimizer.name), seed=seed, fitness_scale="normalised (plasticrl.analysis.scale)")
        save_rule(out / "rule_gen0.json", x0, rule.form, rule.window, fitness=f0, evolutionary_trial=k0, generation=0, **meta)
        save_rule(out / "rule_final.json", xF, rule.form, rule.window, fitness=fF, evolutionary_trial=kF, generation=n_gen - 1, **meta)
        lines = [f"training on {', '.join(train)}: best normalised fitness generation 0 = {f0:.3f} (trial {k0}), best found = {fF:.3f} (trial {kF})",
                 f"training wall time {train_s:.1f} s" + (f", {100 * (1 - kernel_s / train_s):.1f}% of it outside the population kernel"
                                                          if kernel_s > 0 else " (resumed: nothing left to train)")]

        t1 = time.perf_counter()
        online = test_on_tasks(dict(zip(AGENT_LABELS, (x0, xF))), setups, scratch=out / ".partial")
        write_parquet(online, out / "online.parquet")
        source = f"evolved on {'+'.join(train)}"
        df = matrix(online, setups, {a: source for a in AGENT_LABELS})
        df["trained"] = df["test_task"].isin(train)
        df["holdout"] = df["test_task"] == holdout
        write_parquet(df, out / "general.parquet")
        shutil.rmtree(out / ".partial", ignore_errors=True)
        test_s = time.perf_counter() - t1
        info = run_meta(cfg, train_s=train_s, test_s=test_s, wall_s=train_s + test_s)
        write_text(out / "run.json", json.dumps(info, indent=2, default=str) + "\n")
        from plasticrl.report.general import write_general_report  # matplotlib only when a report is written

        report = write_general_report(out, df, info, compare=compare, evolution=evo)
        lines += [f"{label}: " + line for line in matrix_lines(df)]
        lines += [f"testing wall time {test_s:.1f} s",
                  f"wrote {out / 'evolution.parquet'}, online.parquet, general.parquet, rule_gen0.json, rule_final.json, {report}"]
        return Result(out, lines, online=online, evolution=evo, rules={"general_gen0": np.asarray(x0), "general_final": np.asarray(xF)},
                      timing={"train_s": train_s, "kernel_s": kernel_s, "test_s": test_s})

    return Job("general", task, run)
