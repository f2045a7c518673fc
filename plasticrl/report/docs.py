"""``make report``: redraw every generated table of the docs from the committed summaries (``docs/results/``).

A generated table sits in a Markdown file between two markers::

    <!-- generated: study/readings -->
    | ... the table ... |
    <!-- /generated -->

and :data:`GENERATORS` maps its name to a function of the results folder that returns the Markdown.
``python -m plasticrl.report docs`` rewrites every block of ``docs/*.md`` and ``README.md`` in place;
``--check`` only reports the blocks that differ (exit 1), which the test suite runs, so a number quoted
in a generated table is always the one its committed summary gives. Nothing is simulated.
"""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

from plasticrl.analysis import paper
from plasticrl.errors import ConfigError
from plasticrl.runtime.io import write_text
from plasticrl.report import families, study
from plasticrl.report.common import duration
from plasticrl.report.study import choice_markdown, readings_markdown, readings_table
from plasticrl.report.tables import format_number, format_spread, to_markdown

BLOCK = re.compile(r"(<!-- generated: (?P<name>[\w/.-]+) -->\n)(?P<body>.*?)(<!-- /generated -->)", re.S)

def study_cells(results: Path) -> pd.DataFrame:
    return pd.read_csv(Path(results) / "study" / "cells.csv")


#: The seeds the criterion compares, fixed before the grid ran (more seeds are shown, not chosen on).
CHOICE_SEEDS = {0, 1, 2}


def criterion_cells(cells: pd.DataFrame) -> pd.DataFrame:
    """The paper-scale cells the criterion compares: the tasks every candidate reading (not a departure) was
    measured on (mountain car and acrobot; cart pole and NS ran only the default and its profile), and of seeds
    0-2 (:data:`CHOICE_SEEDS`) those every candidate has on each of them, so each is judged on the same draws."""
    from plasticrl.report.study import DEPARTURES

    paper_scale = cells[cells["scale"] == "paper"]
    cand = paper_scale[~paper_scale["reading"].isin(list(DEPARTURES))]
    readings = set(cand["reading"])
    shared = [t for t, g in cand.groupby("task") if set(g["reading"]) == readings]
    paper_scale, cand = paper_scale[paper_scale["task"].isin(shared)], cand[cand["task"].isin(shared)]
    seeds = None
    for _, g in cand.groupby(["reading", "task"]):
        seeds = set(g["seed"]) if seeds is None else seeds & set(g["seed"])
    return paper_scale[paper_scale["seed"].isin((seeds or set()) & CHOICE_SEEDS)]


def study_choice(cells: pd.DataFrame) -> tuple[str, dict[str, str]]:
    """The uniform default (by the criterion over :func:`criterion_cells`) and each Table 2 column's profile,
    its closest reading: on the criterion's tasks from the criterion's cells, elsewhere (reduced budgets, tasks
    outside the criterion) from all of that column's cells. Keyed by column name (``paper.task_label`` at the
    paper's scale, with the budget appended otherwise)."""
    from plasticrl.report.study import choose

    crit = criterion_cells(cells)
    default, _, profile = choose(crit, min_seeds=crit["seed"].nunique())
    judged = cells.index.isin(crit.index) | ((cells["scale"] == "paper") & cells["task"].isin(set(crit["task"])))
    profile.update(choose(cells[~judged], min_seeds=1)[2])
    return default or study.DEFAULT_READING, profile


def _choice(results: Path) -> str:
    cells = criterion_cells(study_cells(results))
    seeds = sorted(set(cells["seed"]))
    return (f"Seeds compared: {', '.join(map(str, seeds))} (of seeds 0-2, fixed before the grid ran, those every "
            "candidate has on every paper-scale task).\n\n"
            + choice_markdown(cells, min_seeds=len(seeds)))


SYNC_READINGS = ("input_major", "output_major", "onehot3", "sync", "sync_horizon", "sync_expected")


def _sync_table(results: Path) -> str:
    """Issue "synchronous rules": the ordered readings (the default input_major, output_major; onehot3, sync's output layer and reset with
    the ordered update) beside the synchronous ones, per task and budget: training fitness, Gen 0 and the
    best rule in testing (median [min, max] over seeds), and Table 2."""
    cells = study_cells(results)
    cells = cells[cells["reading"].isin(SYNC_READINGS)]
    rows = []
    order = {t: i for i, t in enumerate(paper.TASKS)}
    for (task, scale, reading), g in sorted(cells.groupby(["task", "scale", "reading"]),
                                            key=lambda kv: (order.get(kv[0][0], 9), kv[0][1], SYNC_READINGS.index(kv[0][2]))):
        n = len(g)
        cell = lambda col: _cell({"median": g[col].median(), "min": g[col].min(), "max": g[col].max(), "seeds": n})
        rows.append({"Domain (budget)": paper.task_label(task) + ("" if scale == "paper" else f" ({scale})"),
                     "reading": reading, "training fitness": cell("train_fitness"), "test Gen 0": cell("test_gen0"),
                     "test best": cell("test_final"),
                     "Table 2 Gen 0 / Gen 100": f"{format_number(paper.table2_value(task, 'rule_gen0'), compact=True)} / "
                                                f"{format_number(paper.table2_value(task, 'rule_final'), compact=True)}"})
    return to_markdown(pd.DataFrame(rows))


def _cell(r) -> str:
    """"median [min, max] (n)" of a readings-table row (or a mapping with the same keys)."""
    n = int(r["seeds"])
    return f"{format_spread(r['median'], r['min'], r['max'], n)} ({n})"


def _cells_listing(results: Path) -> str:
    """Every run the study tables use: its command, the budget, the training fitness and the test values."""
    cells = study_cells(results).sort_values(["task", "reading", "scale", "seed"])
    show = pd.DataFrame({
        "task": cells["task"], "reading": cells["reading"], "budget": cells["scale"], "seed": cells["seed"],
        "train fitness": [format_number(v) for v in cells["train_fitness"]],
        "Gen 0": [format_number(v, compact=True) for v in cells["test_gen0"]],
        "best": [format_number(v, compact=True) for v in cells["test_final"]],
        "trials min / max": [f"{format_number(a, compact=True)} / {format_number(b, compact=True)}"
                             for a, b in zip(cells["test_final_min_trial"], cells["test_final_max_trial"])],
        "training s": [format_number(v, decimals=0) for v in cells["wall_s"]],
    })
    return to_markdown(show)


def _sarsa_index(results: Path) -> str:
    t = pd.read_csv(Path(results) / "sarsa_index" / "summary.csv")
    rows = []
    for (traces, index), g in t.groupby(["traces", "index"], sort=True):
        g = g.sort_values("seed")
        rows.append({"traces": traces, "tile index": index,
                     **{f"seed {int(r.seed)}": f"{r.mean:.1f} ± {r.se:.2f}" for r in g.itertuples()},
                     "median settle episode": " / ".join(f"{v:g}" for v in g["settle_median"]),
                     "paper": "−103.6"})
    return to_markdown(pd.DataFrame(rows))


def _table2_study(results: Path) -> str:
    """Table 2's evolved cells as the study measured them: the uniform default (by the criterion) and each
    task's profile (its closest reading), median [min, max] over seeds, beside the paper's."""
    cells = study_cells(results)
    default, profile = study_choice(cells)
    t = readings_table(cells)
    rows = []
    for column, g in t.groupby("column", sort=False):
        task = g["task"].iloc[0]
        d = g[g["reading"] == default]
        p = g[g["reading"] == profile.get(column, "")]
        rows.append({"Domain (budget)": column,
                     f"uniform default ({default})": "" if d.empty else _cell(d.iloc[0]),
                     "per-task profile": "" if p.empty else f"{p['reading'].iloc[0]}: {_cell(p.iloc[0])}",
                     "paper Gen 100": format_number(paper.table2_value(task, "rule_final"), compact=True)})
    return to_markdown(pd.DataFrame(rows))


def _cost(results: Path) -> str:
    """The measured cost of the study's paper-scale cells: training wall time per cell (one thread, niced, on the
    shared 2-core machine; each cell's own ``evolution.parquet``), per task and reading."""
    cells = study_cells(results)
    cells = cells[cells["scale"] == "paper"]
    order = {t: i for i, t in enumerate(paper.TASKS)}
    rows = []
    for (task, reading), g in sorted(cells.groupby(["task", "reading"]), key=lambda kv: (order.get(kv[0][0], 9), kv[0][1])):
        w = g["wall_s"]
        rows.append({"task": paper.task_label(task), "reading": reading, "cells": len(g),
                     "training wall per cell, s: median [min, max]": format_spread(w.median(), w.min(), w.max(), len(g)),
                     "total, h": f"{w.sum() / 3600:.2f}"})
    return to_markdown(pd.DataFrame(rows))


#: The committed run of ``make reproduce`` at the paper's scale (its report, ``table2.csv`` and ``cost.csv``),
#: under ``docs/results/``.
REPRODUCTION = Path("reproduce") / "paper"

#: ``agent.seeds`` of ``make reproduce`` (conf/agent/reproduce.yaml), from which the cost block estimates.
FULL_SEEDS = 5


def _reproduction_csv(results: Path, name: str) -> pd.DataFrame:
    path = Path(results) / REPRODUCTION / name
    if not path.is_file():
        raise ConfigError("report docs", f"{path} is missing: it is written by `python -m plasticrl.report redraw "
                                         "outputs/reproduce/paper <dir>` when the reproduction has finished")
    return pd.read_csv(path)


def _table2_reproduced(results: Path) -> str:
    """Table 2 as the committed ``make reproduce`` measured it (``table2.csv``): one row per task and agent, the
    reading (``default`` for the uniform default, the preset of the labelled per-task profile), the budget, median
    [min, max] over seeds, and the paper's number."""
    t = _reproduction_csv(results, "table2.csv")
    order = {a: i for i, a in enumerate(paper.AGENTS + paper.EXTRA_AGENTS)}  # table2_long's order
    tasks = {k: i for i, k in enumerate(paper.TASKS)}
    t = t.assign(_t=t["task"].map(tasks).fillna(len(tasks)), _a=t["agent"].map(order).fillna(len(order)))
    rows = [{"Domain": paper.task_label(r.task), "agent": paper.agent_label(r.agent), "reading": r.reading,
             "budget": "" if pd.isna(r.budget) else r.budget,
             "ours: median [min, max] (seeds)": f"{format_spread(r.median, r.min, r.max, int(r.seeds))} ({int(r.seeds)})",
             "paper": "" if pd.isna(r.paper) else format_number(r.paper, compact=True)}
            for r in t.sort_values(["_t", "_a"]).itertuples(index=False)]
    return to_markdown(pd.DataFrame(rows))


def _cost_reproduced(results: Path) -> str:
    """Each part's measured wall time in the committed ``make reproduce`` (``cost.csv``, summed over the runs of the
    command that ran it), per task, and the evolved cells' cost per seed, from which more seeds are estimated."""
    c = _reproduction_csv(results, "cost.csv")
    tasks = {k: i for i, k in enumerate((*paper.TASKS, "mountain_car_vp"))}
    rows, more = [], 0.0
    for task, g in sorted(c.groupby("task"), key=lambda kv: tasks.get(kv[0], len(tasks))):
        evolve = g[g["part"].str.match(r"^evolve(_s\d+)?$")]
        per_seed = evolve["wall_s"].median() if len(evolve) else float("nan")
        if len(evolve):  # the seeds short of FULL_SEEDS: the default's cells and, where there is one, the profile's
            more += max(FULL_SEEDS - len(evolve), 0) * (per_seed + g.loc[g["part"] == "profile", "wall_s"].sum() / len(evolve))
        rows.append({"task": paper.task_label(task),
                     "parts (wall)": ", ".join(f"{r.part} {duration(r.wall_s)}" for r in g.itertuples(index=False)),
                     "total": duration(g["wall_s"].sum()),
                     "evolved cell per seed: median": "" if pd.isna(per_seed) else duration(per_seed)})
    total = c["wall_s"].sum()
    return (to_markdown(pd.DataFrame(rows)) + f"\nIn all {total / 3600:.2f} core-hours, each part on one thread. {FULL_SEEDS} seeds "
            f"would add about {more / 3600:.1f} core-hours (each task's median cell per seed, and its profile's "
            "mean, for each seed added); a population parallelises over `evaluation.backend=ray` workers, so on n "
            "cores a task's evolved cells take at best its hours over n.\n")


#: The evolved agents of ``table2_seeds.csv`` and the study's column (``cells.csv``) each one is compared with.
STUDY_VALUE = {"rule_gen0": "test_gen0", "rule_final": "test_final", "rule_profile_gen0": "test_gen0",
               "rule_profile": "test_final"}


def _same(a: float, b: float) -> bool:
    """Equal but for the last bits a different order of summation can leave (the two tables average the same
    returns, pandas' way and the study's)."""
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


def _reproduction_vs_study(results: Path) -> str:
    """Each evolved cell of the committed reproduction (``table2_seeds.csv``: Gen 0 and best, per task, reading and
    seed) beside the study's run of the same settings (``cells.csv`` at the paper's scale; the reproduction's
    ``default`` is the study's uniform default), and whether the two are equal."""
    seeds = _reproduction_csv(results, "table2_seeds.csv")
    cells = study_cells(results)
    default = study_choice(cells)[0]
    cells = cells[cells["scale"] == "paper"]
    seeds = seeds[seeds["agent"].isin(list(STUDY_VALUE))]
    rows, n_equal, n_pairs, n_missing = {}, 0, 0, 0
    for r in seeds.itertuples(index=False):
        reading = default if r.reading == "default" else str(r.reading)
        row = rows.setdefault((str(r.task), reading, int(r.seed)), {
            "task": paper.task_label(str(r.task)), "reading": reading + (" (default)" if r.reading == "default" else ""),
            "seed": int(r.seed)})
        kind = "Gen 0" if str(r.agent).endswith("gen0") else "best"
        match = cells[(cells["task"] == r.task) & (cells["reading"] == reading) & (cells["seed"] == r.seed)]
        row[f"{kind}: ours"] = format_number(r.value, compact=True)
        if match.empty:
            row[f"{kind}: study"], n_missing = "not run", n_missing + 1
            continue
        theirs = float(match[STUDY_VALUE[str(r.agent)]].iloc[0])
        same = _same(float(r.value), theirs)
        n_pairs, n_equal = n_pairs + 1, n_equal + same
        row[f"{kind}: study"] = "equal" if same else f"{format_number(theirs, compact=True)} (differs by {r.value - theirs:+.4g})"
    order = {k: i for i, k in enumerate(paper.TASKS)}
    table = pd.DataFrame([rows[k] for k in sorted(rows, key=lambda k: (order.get(k[0], len(order)), k[1], k[2]))])
    cols = ["task", "reading", "seed", "Gen 0: ours", "Gen 0: study", "best: ours", "best: study"]
    table = table.reindex(columns=[c for c in cols if c in table.columns]).fillna("")
    tail = f" ({n_missing} the study did not run)" if n_missing else ""
    return (to_markdown(table) + f"\n{n_equal} of the {n_pairs} values the study also measured are equal to it{tail}.\n")


GENERATORS = {
    "reproduce/study": _reproduction_vs_study,
    "reproduce/table2": _table2_reproduced,
    "reproduce/cost": _cost_reproduced,
    "study/table2": _table2_study,
    "sarsa/index": _sarsa_index,
    "study/readings": lambda res: readings_markdown(study_cells(res)),
    "study/gen0": lambda res: readings_markdown(study_cells(res), "test_gen0"),
    "study/choice": _choice,
    "study/cells": _cells_listing,
    "sync/study": _sync_table,
    "study/cost": _cost,
    **families.GENERATED,
}


#: The committed study's ``study.md``, whose tables are generated blocks over the committed ``cells.csv``.
STUDY_MD = Path("docs") / "results" / "study" / "study.md"


def redraw(root: Path = Path("."), check: bool = False) -> list[str]:
    """Rewrite (or, with ``check``, compare) every generated block under ``root``; return ``file: block`` of those that differ."""
    root = Path(root)
    results = root / "docs" / "results"
    changed = []
    for path in sorted([*(root / "docs").glob("*.md"), root / "README.md", root / STUDY_MD]):
        if not path.exists():
            continue
        text = path.read_text(encoding="utf-8")

        def fill(m: re.Match) -> str:
            name = m.group("name")
            if name not in GENERATORS:
                raise SystemExit(f"plasticrl: error: {path}: unknown generated table {name!r}; known: {', '.join(GENERATORS)}")
            body = GENERATORS[name](results).rstrip("\n") + "\n"
            if body != m.group("body"):
                changed.append(f"{path.relative_to(root)}: {name}")
            return m.group(1) + body + m.group(4)

        new = BLOCK.sub(fill, text)
        if new != text and not check:
            write_text(path, new)  # atomically
    return changed
