"""Issue 35's grid: rule kinds on continuous control, tested on the training body and on a changed one.

``python -m plasticrl.report continuous ROOT [--out O]`` reads every finished cell ``ROOT/<env>/<rule>/s<seed>/``
(the evolve run: ``online.parquet``, ``evolution.parquet``, ``rule_final.json``, ``.hydra/``; and its ``ood/`` test
on the changed body) and writes ``cells.csv`` (one row a cell and seed: :data:`CELL_COLUMNS`), ``curves.csv`` (the
mean return at each episode of a lifetime, per env, rule and body), ``continuous.md`` (each rule's median over seeds,
the U-tests between rule kinds) and ``lifetime.png``. Every file read is parquet, JSON or YAML data; nothing is
simulated.

A test trial starts from random policy weights (``policy.init``); its value is its mean return over the last
``evaluation.last`` episodes of its lifetime. ``test_median`` / ``ood_median``: the median of those values over the
cell's test trials, on the training body / the changed one.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from plasticrl.analysis.stats import mann_whitney, per_trial_means
from plasticrl.errors import ConfigError
from plasticrl.report.common import write_csv, write_markdown
from plasticrl.report.protocol import _yaml
from plasticrl.runtime.io import read_table

CELL_COLUMNS = ("task", "rule", "optimizer", "select", "seed", "test_median", "ood_median", "test_mean", "ood_mean", "gen0_median",
                "train_fitness", "genome", "synapses", "population", "generations", "lifetime_episodes", "max_steps",
                "train_evaluations", "train_env_steps", "train_wall_s", "test_trials", "variant", "command")
RULE_KINDS = ("eq3", "abcd_synapse", "static")


def _task_name(cfg: dict) -> str:
    """The task's name as the run's tables give it (``.hydra/config.yaml`` keeps ``name: ${.id}`` unresolved)."""
    name = str(cfg["task"].get("name"))
    return str(cfg["task"].get("id")) if name.startswith("${") else name


def _command(run: Path) -> str:
    overrides = _yaml(run / ".hydra" / "overrides.yaml") or []
    return "plasticrl " + " ".join(str(o) for o in overrides if not str(o).startswith("hydra."))


def _values(online: pd.DataFrame, agent: str, last: int) -> np.ndarray:
    df = online[online["agent"].astype(str) == agent]
    return per_trial_means(df, last)["mean_return"].to_numpy(float)


def cell_row(run: Path) -> dict:
    run = Path(run)
    cfg = _yaml(run / ".hydra" / "config.yaml") or {}
    last = int(cfg["evaluation"]["last"])
    online = read_table(run / "online.parquet")
    evo = read_table(run / "evolution.parquet")
    final = json.loads((run / "rule_final.json").read_text())
    test, gen0 = _values(online, "rule_final", last), _values(online, "rule_gen0", last)
    ood_path = run / "ood" / "online.parquet"
    ood = _values(read_table(ood_path), "rule_final", last) if ood_path.exists() else np.array([])
    ood_cfg = _yaml(run / "ood" / ".hydra" / "config.yaml") if ood_path.exists() else {}
    t = ood_cfg.get("task", {}) if ood_cfg else {}
    variant = t.get("variant") or {k: v for k, v in (t.get("kwargs") or {}).items()} or ""
    med = lambda a: float(np.median(a)) if a.size else np.nan  # noqa: E731
    fit = cfg["task"]["fitness"]
    return dict(
        task=_task_name(cfg), rule=str(cfg["rule"]["name"]), optimizer=str(cfg["optimizer"]["name"]),
        select=str((cfg.get("evolution") or {}).get("select", "best_ever")), seed=int(cfg.get("seed", 0)), test_median=med(test), ood_median=med(ood), test_mean=float(test.mean()),
        ood_mean=float(ood.mean()) if ood.size else np.nan, gen0_median=med(gen0), train_fitness=float(final["fitness"]),
        genome=len(final["weights"]), synapses=int(final.get("n_synapses") or 0),
        population=int(cfg["optimizer"]["population"]), generations=int(cfg["evolution"]["generations"]),
        lifetime_episodes=int(fit["episodes"]), max_steps=int(cfg["task"]["max_steps"]),
        train_evaluations=int(evo["evaluations"].sum()),
        train_env_steps=int(evo["evaluations"].sum()) * int(fit["trials"]) * int(fit["episodes"]) * int(cfg["task"]["max_steps"]),
        train_wall_s=float(evo["wall_s"].sum()), test_trials=int(test.size),
        variant=json.dumps(variant, sort_keys=True) if variant else "", command=_command(run),
    )


def _runs(root: Path) -> list[Path]:
    runs = sorted(p.parent for p in Path(root).glob("*/*/s*/online.parquet"))
    if not runs:
        raise ConfigError("report", f"no finished cell (<env>/<rule>/s<seed>/online.parquet) under {root}")
    return runs


def summarise(root: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``cells`` (one row a run) and ``curves`` (mean return per lifetime episode, per env, rule and body)."""
    runs = _runs(root)
    cells = pd.DataFrame([cell_row(r) for r in runs], columns=list(CELL_COLUMNS))
    curves = []
    for run in runs:
        cfg = _yaml(run / ".hydra" / "config.yaml")
        for body, path in (("training", run / "online.parquet"), ("changed", run / "ood" / "online.parquet")):
            if not path.exists():
                continue
            df = read_table(path)
            df = df[df["agent"].astype(str) == "rule_final"]
            for ep, g in df.groupby("episode", sort=True):
                curves.append(dict(task=_task_name(cfg), rule=str(cfg["rule"]["name"]),
                                   optimizer=str(cfg["optimizer"]["name"]) + ("" if (cfg.get("evolution") or {}).get(
                                       "select", "best_ever") == "best_ever" else ", validated"),
                                   seed=int(cfg["seed"]),
                                   body=body, episode=int(ep), mean_return=float(g["return"].mean())))
    cells = cells.sort_values(["task", "rule", "optimizer", "select", "seed"], kind="stable").reset_index(drop=True)
    return cells, pd.DataFrame(curves)


def _f(v) -> str:
    return "-" if v is None or (isinstance(v, float) and np.isnan(v)) else f"{v:.1f}"


def cells_table(cells: pd.DataFrame) -> str:
    lines = ["| env | rule | optimizer | final rule | seeds | genome | test: median over seeds [min, max] | changed body | Gen 0 rule | "
             "training fitness | evaluations | env steps | training wall (s) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (task, rule, opt, select), g in cells.groupby(["task", "rule", "optimizer", "select"], sort=False):
        t, o = g["test_median"], g["ood_median"]
        lines.append(f"| {task} | {rule} | {opt} | {select} | {len(g)} | {int(g['genome'].iloc[0]):,} | {_f(t.median())} [{_f(t.min())}, "
                     f"{_f(t.max())}] | {_f(o.median())} [{_f(o.min())}, {_f(o.max())}] | {_f(g['gen0_median'].median())} | "
                     f"{_f(g['train_fitness'].median())} | {int(g['train_evaluations'].median()):,} | "
                     f"{int(g['train_env_steps'].median()):,} | {g['train_wall_s'].median():.0f} |")
    return "\n".join(lines)


def u_tests(cells: pd.DataFrame) -> str:
    """Between two cells that differ in one factor (the rule kind, the optimiser or the final rule's selection), per env
    and body: the seeds' ``test_median`` (``ood_median``) values, two-sided Mann-Whitney U (3 seeds a side: 0.1 is the
    smallest p it can give)."""
    lines = ["| env | body | a | b | median a | median b | seeds a / b | U-test p |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    cells = cells.assign(kind=cells["rule"] + " / " + cells["optimizer"] + " / " + cells["select"])
    order = {k: i for i, k in enumerate(RULE_KINDS)}
    rank = lambda k: (k.split(" / ")[1:] != ["openai_es", "best_ever"], k.split(" / ")[1:], order.get(k.split(" / ")[0], 9))  # noqa: E731
    for task, t in cells.groupby("task", sort=False):
        kinds = sorted(set(t["kind"]), key=rank)
        for body, col in (("training", "test_median"), ("changed", "ood_median")):
            for i, a in enumerate(kinds):
                for b in kinds[i + 1:]:
                    if sum(u != v for u, v in zip(a.split(" / "), b.split(" / "))) != 1:
                        continue
                    x = t[t["kind"] == a][col].dropna().to_numpy(float)
                    y = t[t["kind"] == b][col].dropna().to_numpy(float)
                    if x.size and y.size:
                        p = mann_whitney(x, y)[1]
                        lines.append(f"| {task} | {body} | {a} | {b} | {_f(np.median(x))} | {_f(np.median(y))} | "
                                     f"{x.size} / {y.size} | {p:.3g} |")
    return "\n".join(lines)


def figure(curves: pd.DataFrame, path: Path) -> Path:
    """Return against episode within a lifetime, per env (columns) and body (line style), one colour a rule."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(dict.fromkeys(curves["task"]))
    fig, axes = plt.subplots(1, len(tasks), figsize=(6 * len(tasks), 5.6), squeeze=False)
    for ax, task in zip(axes[0], tasks):
        t = curves[curves["task"] == task]
        for i, ((rule, opt), g) in enumerate(t.groupby(["rule", "optimizer"], sort=True)):
            for body, style in (("training", "-"), ("changed", "--")):
                b = g[g["body"] == body].groupby("episode")["mean_return"].mean()
                if len(b):
                    ax.plot(b.index + 1, b.to_numpy(), style, marker="o", color=f"C{i}", label=f"{rule} / {opt}, {body} body")
        ax.set_title(task)
        ax.set_xticks(sorted(set(t["episode"] + 1)))
        ax.set_xlabel("episode of the lifetime")
        ax.set_ylabel("return (mean over test trials and seeds)")
        ax.legend(fontsize=6.5, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.14))
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_continuous(root: Path, out: Path | None = None, draw: bool = True) -> Path:
    out = Path(out or root)
    out.mkdir(parents=True, exist_ok=True)
    cells, curves = summarise(root)
    write_csv(cells, out / "cells.csv", index=False)
    write_csv(curves, out / "curves.csv", index=False)
    text = ["# Issue 35: rule kinds on continuous control", "",
            "Drawn by `python -m plasticrl.report continuous` from the run folders; every row of `cells.csv` has the "
            "command of its evolve run (the changed body's test: the same command with `agent=rule` and the variant, "
            "`docs/results/continuous/commands.sh`). Test values are each test trial's return over the last "
            "`evaluation.last` episodes of its lifetime, from random starting weights; `test` / `changed body`: the "
            "median over a cell's trials, then over seeds.", "", cells_table(cells), "",
            "## One factor at a time (Mann-Whitney U across seeds)", "", u_tests(cells), ""]
    write_markdown(out / "continuous.md", text)
    if draw and len(curves):
        figure(curves, out / "lifetime.png")
    return out / "cells.csv"
