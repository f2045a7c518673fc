"""Issue 34's protocol grid: the final rule's selection x the CoSyNe scheme, per task and seed.

``python -m plasticrl.report protocol ROOT [--out O]`` reads every finished run folder
``ROOT/<task>/<scheme>_<select>[_<tag>]/s<seed>/`` (``evolution.parquet``, ``online.parquet``, ``rule_final.json``,
``validation.parquet`` where the rule was validated, ``.hydra/``: YAML data, never code) and writes ``cells.csv``
(one row per run: :data:`CELL_COLUMNS`) and ``protocol.md`` (each cell's median over seeds beside the paper, and
a Mann-Whitney U-test across seeds for each factor). Nothing is simulated.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from plasticrl.analysis import paper
from plasticrl.errors import ConfigError
from plasticrl.runtime.io import read_table
from plasticrl.analysis.stats import mann_whitney, run_values, spread
from plasticrl.report.common import write_csv, write_markdown
from plasticrl.report.report import horizon_values

#: ``cells.csv``'s columns: the cell's factors, what training, validation and the test measured, and the cost.
CELL_COLUMNS = ("task", "scheme", "select", "tag", "seed", "train_fitness", "validation_mean", "fitness_window",
                "first_50", "last", "gen0_last", "train_evaluations", "validation_trials", "validation_episodes",
                "train_wall_s", "validation_wall_s", "command")


def _yaml(path: Path):
    import yaml

    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError("report", f"{path} is not readable YAML ({type(exc).__name__})") from None


def cell_row(run: Path) -> dict:
    """One finished run folder as a :data:`CELL_COLUMNS` row."""
    run = Path(run)
    cfg = _yaml(run / ".hydra" / "config.yaml") or {}
    overrides = _yaml(run / ".hydra" / "overrides.yaml") or []
    task = str(cfg["task"]["name"])
    online = read_table(run / "online.parquet")
    evo = read_table(run / "evolution.parquet")
    final = json.loads((run / "rule_final.json").read_text())
    values = run_values(online).astype({"agent": str})  # Table 2's value over the whole table, as table2_seeds.csv
    value = {a: float(values[values["agent"] == a]["value"].iloc[0]) for a in ("rule_final", "rule_gen0")}
    h = horizon_values(online[online["agent"].astype(str) == "rule_final"])
    val = read_table(run / "validation.parquet") if (run / "validation.parquet").exists() else None
    scheme = str((cfg.get("optimizer") or {}).get("scheme", "jmlr"))
    select = str((cfg.get("evolution") or {}).get("select", "best_ever"))
    parts = run.parent.name.split("_", 2) if run.parent.name.count("_") >= 2 else []
    return dict(
        task=task, scheme=scheme, select=select,
        tag=parts[2] if len(parts) == 3 and not run.parent.name.endswith(("best_ever", "validated")) else "",
        seed=int(cfg.get("seed", 0)), train_fitness=float(final["fitness"]),
        validation_mean=float(final.get("validation_mean", np.nan)),
        fitness_window=float(h["fitness_window"].iloc[0]), first_50=float(h["first_50"].iloc[0]),
        last=value["rule_final"], gen0_last=value["rule_gen0"],
        train_evaluations=int(evo["evaluations"].sum()),
        validation_trials=int(val["evaluations"].sum()) if val is not None else 0,
        validation_episodes=int((final.get("validation") or {}).get("episodes", 0)),
        train_wall_s=float(evo["wall_s"].sum()),
        validation_wall_s=float(val["wall_s"].sum()) if val is not None else 0.0,
        command="plasticrl " + " ".join(str(o) for o in overrides if not str(o).startswith("hydra.")),
    )


def summarise(root: Path) -> pd.DataFrame:
    """Every finished run folder under ``root`` (one holding ``online.parquet``) as :func:`cell_row`."""
    runs = sorted(p.parent for p in Path(root).glob("*/*/s*/online.parquet"))
    if not runs:
        raise ConfigError("report", f"no finished run folder (<task>/<cell>/s<seed>/online.parquet) under {root}")
    cells = pd.DataFrame([cell_row(r) for r in runs], columns=list(CELL_COLUMNS))
    return cells.sort_values(["task", "scheme", "select", "tag", "seed"], kind="stable").reset_index(drop=True)


def _fmt(v) -> str:
    return "-" if v is None or (isinstance(v, float) and np.isnan(v)) else f"{v:.1f}"


def cells_table(cells: pd.DataFrame) -> str:
    """Per task and cell: median [min, max] over seeds of the last-200 test value, and the medians of the
    training fitness, validation mean, fitness window and first 50 episodes; the evaluations spent."""
    lines = ["| task | scheme | select | seeds | test, last episodes: median [min, max] | paper | train fitness | "
             "validation | fitness window | first 50 | evaluations (training + validation trials) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    keys = ["task", "scheme", "select", "tag"]
    for (task, scheme, select, tag), g in cells.groupby(keys, sort=False):
        med, lo, hi = spread(g["last"])
        label = select + (f" ({tag})" if tag else "")
        lines.append(f"| {task} | {scheme} | {label} | {len(g)} | {_fmt(med)} [{_fmt(lo)}, {_fmt(hi)}] | "
                     f"{_fmt(paper.table2_value(task, 'rule_final'))} | {_fmt(g['train_fitness'].median())} | "
                     f"{_fmt(g['validation_mean'].median())} | {_fmt(g['fitness_window'].median())} | "
                     f"{_fmt(g['first_50'].median())} | {int(g['train_evaluations'].median()):,} + "
                     f"{int(g['validation_trials'].median()):,} |")
    return "\n".join(lines)


def factor_tests(cells: pd.DataFrame) -> str:
    """Each factor's effect per task: the other factor held, the two levels' last-200 values across seeds,
    their medians, and the two-sided Mann-Whitney U p-value (with 5 seeds a side, 0.008 is the smallest p); and
    pooled over both levels of the other factor."""
    lines = ["| task | factor | held | a | b | median a | median b | seeds a / b | U-test p |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    plain = cells[cells["tag"] == ""]
    for task, t in plain.groupby("task", sort=False):
        for factor, other, (a, b) in (("select", "scheme", ("best_ever", "validated")),
                                      ("scheme", "select", ("jmlr", "cosyne11"))):
            groups = [(f"{other}={held}", g) for held, g in t.groupby(other, sort=True)]
            levels = [set(t[t[factor] == v][other]) for v in (a, b)]
            if len(levels[0] & levels[1]) >= 2:  # pooled only where each level of the factor met both of the other
                groups.append((f"{other} pooled", t[t[other].isin(levels[0] & levels[1])]))
            for held, g in groups:
                x = g[g[factor] == a]["last"].to_numpy(float)
                y = g[g[factor] == b]["last"].to_numpy(float)
                if x.size == 0 or y.size == 0:
                    continue
                _, p = mann_whitney(x, y)
                lines.append(f"| {task} | {factor} | {held} | {a} | {b} | {_fmt(np.median(x))} | "
                             f"{_fmt(np.median(y))} | {x.size} / {y.size} | {p:.3g} |")
    return "\n".join(lines)


def write_protocol(root: Path, out: Path | None = None) -> Path:
    """``cells.csv`` and ``protocol.md`` from the run folders under ``root`` (into ``out``, default ``root``)."""
    out = Path(out or root)
    out.mkdir(parents=True, exist_ok=True)
    cells = summarise(root)
    write_csv(cells, out / "cells.csv", index=False)
    text = ["# Issue 34: the final rule's selection and the CoSyNe scheme", "",
            "Drawn by `python -m plasticrl.report protocol` from the run folders; every row of `cells.csv` has the "
            "command that made it. The test is 30 trials x 1000 episodes (Table 2's last 200 episodes); "
            "`fitness window` is the test over the episodes the fitness scores (8-10), `first 50` its first 50.", "",
            cells_table(cells), "", "## Each factor, the other held (Mann-Whitney U across seeds)", "",
            factor_tests(cells), ""]
    write_markdown(out / "protocol.md", text)
    return out / "cells.csv"
