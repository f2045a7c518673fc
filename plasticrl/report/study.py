"""The study (``make study``): readings x tasks x seeds, summarised run by run, and the default chosen from it.

* :func:`summarise_run` — one row per run folder: its Table 2 values (Gen 0 and the best rule), training
  fitness, generations reached, branches, wall time, the run id and the command that makes it;
* :func:`collect` — those rows for every cell under a study root (``<task>/<reading>/s<seed>/``);
* :func:`readings_table` — reading x task: median [min, max] over seeds of the best rule's Table 2 value;
* :func:`choose` — the uniform default (the reading with the smallest worst-task gap to Table 2's
  Gen 100 column, median over seeds) and the per-task profile (each task's closest reading);
* :func:`write_study` — ``study.md``, ``cells.csv``, ``readings.csv`` into a folder;
  ``python -m plasticrl.report study ROOT... [--out OUT]`` and the sweep's callback call it.

Everything is read from parquet and YAML files (``OmegaConf.load``: data only); nothing executes.
The cell rows (``cells.csv``) are small: they are what ``docs/results/study/`` commits, and every table
of the docs about the study is redrawn from them (:mod:`plasticrl.report.docs`).
"""

from __future__ import annotations

import functools
import math
import re
from pathlib import Path

import pandas as pd
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from plasticrl.analysis import paper
from plasticrl.analysis.stats import run_values, spread
from plasticrl.report.common import gap, write_csv, write_markdown
from plasticrl.report.tables import format_number, format_spread, to_markdown

#: Columns of :func:`summarise_run`'s rows, in order.
CELL_COLUMNS = ("task", "reading", "scale", "seed", "run", "evolution_trials", "generations", "train_fitness", "test_gen0",
                "test_final", "test_final_min_trial", "test_final_max_trial", "test_trials", "branches_final",
                "wall_s", "command", "trials_at_target", "target_generations", "test_trials_at_target")

#: The reading the uniform default composes to (conf/config.yaml), chosen by :func:`choose` over seeds 0-2;
#: tests/test_study.py holds this, the config and the committed cells together.
DEFAULT_READING = "input_major"

#: Readings that depart from Section 3.5's protocol (not only a reading of what it leaves open).
DEPARTURES = {"expected": "fitness: exact expectation over tie-break branches (Section 3.5 samples trials)",
              "sync": "synchronous rule (Section 5's z^-n), not the paper's ordered update",
              "horizon": "fitness over 30 episodes, last 10 (Section 3.5: 10, last 3)",
              "sync_horizon": "sync and horizon together", "sync_expected": "sync and expected together",
              "input_expected": "the single-protocol candidate: input-major order (the default) with the expected fitness"}


def cell_command(run_dir: Path, task: str, reading: str, seed: int) -> str:
    """The command that makes the cell in ``run_dir``: ``plasticrl task=<task> +reading=<reading> seed=<seed>``
    and the other overrides the run was made with (``.hydra/overrides.yaml``: a budget, a sweep folder), less
    the study, display and thread ones. The reading is the folder's name (the study's layout), which also
    stands for a fitness mode the run spelled out (``task.fitness.mode=...``)."""
    path = Path(run_dir) / ".hydra" / "overrides.yaml"
    extra = []
    if path.exists():
        from omegaconf import OmegaConf

        drop = ("hydra.", "hydra/", "+experiment=study", "evaluation.progress=", "threads=", "+reading=",
                "task.fitness.mode=", "task=", "seed=")
        extra = [str(o) for o in OmegaConf.load(path) if not str(o).startswith(drop)]
    return " ".join(["plasticrl", f"task={task}", f"+reading={reading}", f"seed={seed}", *extra])


PAPER_SCALE = {"evolution_trials": 10, "generations": 100, "test_trials": 30}


def scale_label(row: dict, max_steps: int | None, default_max_steps: int | None) -> str:
    """"paper" for Section 3.5's budget (10 x 100 generations, 30 test trials, the task's episode cap),
    else what differs, e.g. "3 x 100, cap 2000"."""
    same = all(row[k] == v for k, v in PAPER_SCALE.items()) and max_steps == default_max_steps
    if same:
        return "paper"
    text = f"{row['evolution_trials']} x {row['generations']}"
    if row["test_trials"] != PAPER_SCALE["test_trials"]:
        text += f", {row['test_trials']} test trials"
    if max_steps != default_max_steps:
        text += f", cap {max_steps}"
    return text


@functools.lru_cache(maxsize=None)
def _default_max_steps(task: str) -> int | None:
    """The task's own episode cap (its composed config: a task file may inherit it)."""
    from plasticrl.config import compose

    try:
        return int(compose([f"task={task}"]).task.max_steps)
    except Exception:  # a task this install does not know
        return None


def summarise_run(run_dir: Path, task: str, reading: str, seed: int) -> dict:
    """One row of :data:`CELL_COLUMNS` for the finished run in ``run_dir``."""
    from omegaconf import OmegaConf

    run_dir = Path(run_dir)
    online = pd.read_parquet(run_dir / "online.parquet")
    evo = pd.read_parquet(run_dir / "evolution.parquet")
    values = run_values(online).set_index("agent")["value"]
    means = online.assign(agent=online["agent"].astype(str))
    final = means[means["agent"] == "rule_final"]
    last = paper.last_episodes(task)
    per_trial = final.sort_values(["trial", "episode"]).groupby("trial")["return"].apply(lambda r: r.iloc[-last:].mean())
    branches = None
    log = run_dir / "plasticrl.log"
    if log.exists():  # the summary line of the tested rule names its branches: "[3 branches: ..."
        for line in log.read_text(errors="replace").splitlines():
            found = re.search(r"rule_final on .*\[(\d+) branch", line)
            if found:  # the last one: a run tested again logs twice
                branches = int(found.group(1))
    cfg_path = run_dir / ".hydra" / "config.yaml"
    max_steps = int(OmegaConf.load(cfg_path).task.max_steps) if cfg_path.exists() else _default_max_steps(task)
    row = {
        "task": task, "reading": reading, "scale": "", "seed": int(seed), "run": str(online["run"].astype(str).iloc[0]),
        "evolution_trials": int(evo["trial"].nunique()), "generations": int(evo["generation"].max()) + 1,
        "train_fitness": float(evo["best_ever"].max()),
        "test_gen0": float(values.get("rule_gen0", math.nan)), "test_final": float(values.get("rule_final", math.nan)),
        "test_final_min_trial": float(per_trial.min()), "test_final_max_trial": float(per_trial.max()),
        "test_trials": int(final["trial"].nunique()), "branches_final": branches,
        "wall_s": round(float(evo["wall_s"].sum()), 1), "command": cell_command(run_dir, task, reading, seed),
    }
    row["scale"] = scale_label(row, max_steps, _default_max_steps(task))
    target = OmegaConf.select(OmegaConf.load(cfg_path), "evolution.target") if cfg_path.exists() else None
    row.update(target_columns(evo, per_trial, target))
    return row


def target_columns(evo: pd.DataFrame, per_trial: pd.Series, target) -> dict:
    """With ``evolution.target`` set: how many evolutionary trials reached it, the generation at which each did
    (space-separated, by trial), and how many test trials of the best rule average the target over the last
    episodes (cart pole: balanced the whole window). Empty without a target (or a table from before the column)."""
    if target is None or "at_target" not in evo.columns:
        return {"trials_at_target": None, "target_generations": None, "test_trials_at_target": None}
    first = evo[evo["at_target"].astype(bool)].groupby("trial")["generation"].min().sort_index()
    return {"trials_at_target": int(len(first)), "target_generations": " ".join(str(int(g)) for g in first),
            "test_trials_at_target": int((per_trial >= float(target)).sum())}


def collect(root: Path) -> pd.DataFrame:
    """:func:`summarise_run` of every finished cell ``<task>/<reading>/s<seed>/`` under ``root``."""
    rows = []
    for online in sorted(Path(root).glob("*/*/s*/online.parquet")):
        d = online.parent
        seed_text = d.name[1:]
        if not seed_text.isdigit() or not (d / "evolution.parquet").exists():
            continue
        rows.append(summarise_run(d, d.parent.parent.name, d.parent.name, int(seed_text)))
    return pd.DataFrame(rows, columns=list(CELL_COLUMNS))


def readings_table(cells: pd.DataFrame, column: str = "test_final") -> pd.DataFrame:
    """Reading x task: ``median``, ``min``, ``max`` over seeds of ``column``, ``seeds``, ``paper``, ``gap``
    (``|median - paper| / |paper|``, the paper's Table 2 value of that column: Gen 100 for ``test_final``)."""
    agent = {"test_final": "rule_final", "test_gen0": "rule_gen0"}[column]
    rows = []
    for (reading, task, scale), g in cells.groupby(["reading", "task", "scale"], sort=False):
        med, lo, hi = spread(g[column])
        ref = paper.table2_value(task, agent)
        rows.append({"reading": reading, "task": task, "scale": scale, "column": column_name(task, scale),
                     "seeds": int(len(g)), "median": med, "min": lo, "max": hi, "paper": ref, "gap": abs(gap(med, ref))})
    out = pd.DataFrame(rows, columns=["reading", "task", "scale", "column", "seeds", "median", "min", "max", "paper", "gap"])
    order = {t: i for i, t in enumerate(paper.TASKS)}
    return out.sort_values(["task", "scale", "reading"], key=lambda s: s.map(order) if s.name == "task" else s).reset_index(drop=True)


def column_name(task: str, scale: str) -> str:
    """A task's column in the study's tables: its label, with the budget when it is not the paper's."""
    return paper.task_label(task) + ("" if scale == "paper" else f" ({scale})")


def choose(cells: pd.DataFrame, min_seeds: int = 1) -> tuple[str | None, pd.DataFrame, dict[str, str]]:
    """The uniform default and the per-task profile, by the stated criterion.

    Only readings of what the paper leaves open are candidates: a departure from its protocol
    (:data:`DEPARTURES`: the expected fitness, a longer horizon, the synchronous rule) is shown beside
    them but can be neither the default nor a task's profile, since every stated setting stays a default.
    Among readings with at least ``min_seeds`` seeds on **every** task that some reading covers with
    that many (so each candidate is judged on the same tasks), the default is the one whose worst task
    has the smallest gap ``|median over seeds - Table 2 Gen 100| / |Gen 100|``; ties by the mean gap.
    Returns ``(default, criterion table, profile)``: the table has one row per candidate (its gap per
    task, ``worst``, ``mean``; sorted best first), the profile maps each task to its closest reading
    (over all readings with ``min_seeds`` seeds on it).
    """
    table = readings_table(cells)
    table = table[(table["seeds"] >= min_seeds) & ~table["reading"].isin(list(DEPARTURES))]
    if table.empty:
        return None, pd.DataFrame(), {}
    wide = table.pivot(index="reading", columns="column", values="gap")
    tasks = list(dict.fromkeys(table["column"]))
    wide = wide[tasks]
    profile = {t: str(wide[t].dropna().idxmin()) for t in tasks if wide[t].notna().any()}  # keyed by column name
    candidates = wide.dropna()  # a candidate covers every task
    if candidates.empty:
        return None, pd.DataFrame(), profile
    crit = candidates.assign(worst=candidates.max(axis=1), mean=candidates.mean(axis=1))
    crit = crit.sort_values(["worst", "mean"]).reset_index()
    return str(crit["reading"].iloc[0]), crit, profile


def readings_markdown(cells: pd.DataFrame, column: str = "test_final") -> str:
    """Reading x task, each cell "median [min, max] (n)", the paper's value in the last row."""
    t = readings_table(cells, column)
    columns = dict(zip(t["column"], t["task"]))
    readings = sorted(dict.fromkeys(t["reading"]), key=lambda r: (r != DEFAULT_READING, r in DEPARTURES, r))
    rows = []
    for r in readings:
        row = {"reading": r + (" (departure)" if r in DEPARTURES else " (default)" if r == DEFAULT_READING else "")}
        for col in columns:
            sel = t[(t["reading"] == r) & (t["column"] == col)]
            row[col] = "" if sel.empty else \
                f"{format_spread(*sel[['median', 'min', 'max']].iloc[0], int(sel['seeds'].iloc[0]))} ({int(sel['seeds'].iloc[0])})"
        rows.append(row)
    agent = {"test_final": "rule_final", "test_gen0": "rule_gen0"}[column]
    rows.append({"reading": "paper (Table 2)", **{c: format_number(paper.table2_value(task, agent), compact=True) for c, task in columns.items()}})
    return to_markdown(pd.DataFrame(rows))


def choice_markdown(cells: pd.DataFrame, min_seeds: int = 1) -> str:
    """The criterion table (gap per task, worst, mean; best first) and the chosen default and profile."""
    default, crit, profile = choose(cells, min_seeds)
    if default is None:
        return "No finished cells.\n"
    show = crit.copy()
    for c in show.columns[1:]:
        show[c] = [f"{100 * v:.1f}%" for v in show[c]]
    lines = [to_markdown(show), "",
             f"Uniform default by the criterion (smallest worst-task gap of the median over seeds to Table 2's "
             f"Gen 100, readings with >= {min_seeds} seed(s) on the same tasks; departures from the paper's protocol "
             f"are not candidates): **{default}**.", "",
             "Per-task profile, closest to the paper on each task (a labelled profile, not the paper's setting): "
             + ", ".join(f"{t}: {r}" for t, r in profile.items()) + "."]
    return "\n".join(lines) + "\n"


def write_study(roots, out: Path | None = None, cells: pd.DataFrame | None = None) -> Path:
    """``study.md``, ``cells.csv`` and ``readings.csv`` for the study under ``roots`` (one folder or several;
    into ``out``, default the first)."""
    roots = [Path(roots)] if isinstance(roots, (str, Path)) else [Path(r) for r in roots]
    root = ", ".join(map(str, roots))
    out = Path(out or roots[0])
    out.mkdir(parents=True, exist_ok=True)
    cells = pd.concat([collect(r) for r in roots], ignore_index=True) if cells is None else cells
    write_csv(cells, out / "cells.csv", index=False)
    write_csv(readings_table(cells), out / "readings.csv", index=False)
    text = ["# Study: readings x tasks x seeds", "",
            f"{len(cells)} finished cell(s) under `{root}`; each is `plasticrl task=<task> +reading=<reading> seed=<seed>` "
            "at the paper's scale unless the cell's row says otherwise (cells.csv: generations, trials).", "",
            "## The best evolved rule (Table 2's Gen 100 column): median [min, max] (seeds)", "",
            readings_markdown(cells), "",
            "## Generation 0's best rule: median [min, max] (seeds)", "", readings_markdown(cells, "test_gen0"), "",
            "## The default, chosen by the criterion", "", choice_markdown(cells)]
    return write_markdown(out / "study.md", text)


class StudyCallback(Callback):
    """``on_multirun_end``: the study's tables over the sweep directory."""

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        print(f"study: {write_study(Path(config.hydra.sweep.dir))}")
