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


#: The protocol a candidate must beat to become the uniform default (today's).
BASELINE = ("jmlr", "best_ever")
#: Gaps closer than this (a fraction of the paper's value) count as equal in :func:`choose_protocol`.
TIE = 0.01
#: A protocol "holds" a task when its median is within this fraction of the paper's value.
HOLDS = 0.05


def baseline_cells(seeds: pd.DataFrame, cells: pd.DataFrame) -> pd.DataFrame:
    """The committed reproduction's uniform-default cells (``table2_seeds.csv``: ``rule_final``, reading
    ``default``) as :data:`BASELINE` rows, for the tasks the grid did not run under the baseline itself."""
    have = set(cells[(cells["scheme"] == BASELINE[0]) & (cells["select"] == BASELINE[1])]["task"])
    rows = seeds[(seeds["agent"] == "rule_final") & (seeds["reading"] == "default") & ~seeds["task"].isin(have)]
    return pd.DataFrame({"task": rows["task"], "scheme": BASELINE[0], "select": BASELINE[1], "tag": "",
                         "seed": rows["seed"].astype(int), "last": rows["value"].astype(float),
                         "command": "table2_seeds.csv"})


def protocol_gaps(cells: pd.DataFrame, min_seeds: int = 3) -> pd.DataFrame:
    """One row per protocol (scheme, select) with at least ``min_seeds`` seeds on every task that any protocol
    covers with that many: each task's gap ``|median over seeds - paper| / |paper|`` (Table 2's Gen 100 value)."""
    plain = cells[cells["tag"].fillna("") == ""]
    n = plain.groupby(["scheme", "select", "task"])["seed"].nunique()
    n = n[n >= min_seeds]
    tasks = sorted(set(n.index.get_level_values("task")))
    rows = []
    if not tasks:  # nothing measured with that many seeds: no protocol is judged
        return pd.DataFrame(columns=["scheme", "select"])
    for (scheme, select), g in plain.groupby(["scheme", "select"], sort=True):
        if not all((scheme, select, t) in n.index for t in tasks):
            continue
        gaps = {}
        for t in tasks:
            want = paper.table2_value(t, "rule_final")
            gaps[t] = abs(float(g[g["task"] == t]["last"].median()) - want) / abs(want)
        rows.append({"scheme": scheme, "select": select, **gaps})
    return pd.DataFrame(rows, columns=["scheme", "select", *tasks])


def _order_key(gaps: list[float], tie: float) -> tuple:
    """Worst gap first, then the next worst, ...; each rounded down to a multiple of ``tie``."""
    return tuple(int(g // tie) for g in sorted(gaps, reverse=True))


def choose_protocol(cells: pd.DataFrame, min_seeds: int = 3, tie: float = TIE) -> tuple[tuple[str, str] | None, pd.DataFrame]:
    """The uniform default's protocol by the criterion stated before the runs (docs/semantics.md, "Choosing the
    default protocol"): among protocols measured with ``min_seeds`` seeds on the same tasks, the one whose
    gaps, worst first, are smallest, gaps within ``tie`` of each other counting as equal (so a cell no protocol
    reaches, cart pole's, cannot decide by noise); on a full tie the baseline stays. Returns the choice (None when
    no protocol covers every task) and the gap table, best first, with ``worst`` and ``holds`` (tasks within
    :data:`HOLDS`)."""
    table = protocol_gaps(cells, min_seeds)
    if table.empty:
        return None, table
    tasks = [c for c in table.columns if c not in ("scheme", "select")]
    keys = [_order_key([r[t] for t in tasks], tie) + ((scheme, select) != BASELINE,)
            for (scheme, select), r in zip(zip(table["scheme"], table["select"]), table.to_dict("records"))]
    table = table.assign(worst=table[tasks].max(axis=1), holds=(table[tasks] <= HOLDS).sum(axis=1),
                         _key=keys).sort_values("_key", kind="stable").drop(columns="_key").reset_index(drop=True)
    return (str(table["scheme"].iloc[0]), str(table["select"].iloc[0])), table


def choice_markdown(cells: pd.DataFrame, min_seeds: int = 3) -> str:
    choice, table = choose_protocol(cells, min_seeds)
    if choice is None:
        return f"No protocol has {min_seeds} seeds on every task yet."
    tasks = [c for c in table.columns if c not in ("scheme", "select", "worst", "holds")]
    lines = ["| scheme | select | " + " | ".join(f"gap {t}" for t in tasks) + " | worst | tasks within 5% |",
             "| --- | --- | " + " | ".join("---" for _ in tasks) + " | --- | --- |"]
    for r in table.to_dict("records"):
        lines.append(f"| {r['scheme']} | {r['select']} | " + " | ".join(f"{100 * r[t]:.1f}%" for t in tasks)
                     + f" | {100 * r['worst']:.1f}% | {r['holds']} of {len(tasks)} |")
    plain = cells[cells["tag"].fillna("") == ""]
    seen = set(zip(table["scheme"], table["select"]))
    short = []
    for (scheme, select), g in plain.groupby(["scheme", "select"], sort=True):
        if (scheme, select) not in seen:
            n = g.groupby("task")["seed"].nunique()
            short.append(f"{scheme}, {select} (" + ", ".join(f"{t}: {int(n.get(t, 0))}" for t in tasks
                                                           if n.get(t, 0) < min_seeds) + ")")
    return "\n".join([f"Chosen: `optimizer.scheme={choice[0]} evolution.select={choice[1]}` (tasks compared: "
                      f"{', '.join(tasks)}; {min_seeds}+ seeds each).", "", *lines]
                     + (["", f"Not yet judged, short of {min_seeds} seeds (seeds so far): " + "; ".join(short) + "."]
                        if short else []))


CELL_KEY = ["task", "scheme", "select", "tag", "seed"]


def merge_cells(cells: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """``cells`` with ``new``'s rows added, a row of the same cell and seed (:data:`CELL_KEY`) replaced by ``new``'s."""
    key = lambda df: pd.MultiIndex.from_frame(df[CELL_KEY].astype(str))  # noqa: E731
    kept = cells[~key(cells).isin(key(new))]
    merged = pd.concat([kept, new], ignore_index=True)
    return merged.sort_values(CELL_KEY, kind="stable").reset_index(drop=True)


def write_protocol(root: Path, out: Path | None = None, seeds: Path | None = None, add=()) -> Path:
    """``cells.csv`` and ``protocol.md`` from the run folders under ``root`` (into ``out``, default ``root``), or
    ``protocol.md`` from ``root`` when it is a ``cells.csv`` (into its folder by default); ``add``: folders whose
    finished runs join ``root``'s cells (a cell and seed already there replaced), so runs made later, on another
    machine, join the committed ``cells.csv``; ``seeds``, a ``table2_seeds.csv``, adds the baseline's cells on tasks
    the grid did not run it on (to the criterion only: ``cells.csv`` keeps the grid's runs)."""
    root = Path(root)
    if root.suffix == ".csv":  # a committed cells.csv: protocol.md redrawn from it, no run folder needed
        out = Path(out or root.parent)
        cells = pd.read_csv(root, dtype={"tag": str})
        cells["tag"] = cells["tag"].fillna("")
    else:
        out = Path(out or root)
        cells = summarise(root)
    for folder in add:
        cells = merge_cells(cells, summarise(Path(folder)))
    out.mkdir(parents=True, exist_ok=True)
    if root.suffix != ".csv" or add or root.resolve() != (out / "cells.csv").resolve():
        write_csv(cells, out / "cells.csv", index=False)
    judged = cells if seeds is None else pd.concat([cells, baseline_cells(pd.read_csv(seeds), cells)], ignore_index=True)
    text = ["# Issue 34: the final rule's selection and the CoSyNe scheme", "",
            "Drawn by `python -m plasticrl.report protocol` from the run folders (or their committed `cells.csv`); every row of `cells.csv` has the "
            "command that made it. The test is 30 trials x 1000 episodes (Table 2's last 200 episodes); "
            "`fitness window` is the test over the episodes the fitness scores (8-10), `first 50` its first 50.", "",
            cells_table(cells), "", "## Each factor, the other held (Mann-Whitney U across seeds)", "",
            factor_tests(cells), "", "## The default, by the stated criterion", "",
            "Gap: |median over seeds - paper| / |paper|; worst gap first, gaps within 1 point equal, the baseline "
            f"({BASELINE[0]}, {BASELINE[1]}) kept on a tie" + ("; its cells on tasks the grid did not run it on are the "
            "committed reproduction's (`table2_seeds.csv`)" if seeds is not None else "") + ".", "",
            choice_markdown(judged), ""]
    write_markdown(out / "protocol.md", text)
    return out / "cells.csv"
