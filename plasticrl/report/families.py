"""The families grid (``plasticrl +experiment=families``, issue 22): rule form x optimiser x task x seed.

* :func:`summarise_cell` — one row per run folder ``<task>/<rule>/<optimizer>/s<seed>/``: the fitness
  evaluations it spent, its training fitness (the best rule's), the test median of ``rule_gen0`` and
  ``rule_final`` (the median over test trials of each trial's mean return over the last ``evaluation.last``
  episodes) and the command that makes the cell;
* :func:`collect` — those rows for a sweep root, in a fixed order (``cells.csv``);
* :func:`families_table` — task x rule x optimiser: the test median as median [min, max] over seeds;
* :func:`figure` — test return against fitness evaluations (``rule_gen0`` after generation 0's evaluations,
  ``rule_final`` after all of them; median over seeds), beside the training curves;
* ``python -m plasticrl.report families ROOT [--out DIR] [--figure F.png]``.

Everything is read from parquet and YAML (``OmegaConf.load``); nothing executes. ``cells.csv`` is small and is
what ``docs/results/families/`` commits; the table and figure are redrawn from it and the training curves
(``curves.csv``, also committed).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from plasticrl.runtime.io import read_table
from plasticrl.analysis.stats import per_trial_means
from plasticrl.report.common import write_csv
from plasticrl.report.tables import format_number, to_markdown

RULES = ("eq3", "abcd", "abcd_mod", "abcd_synapse")
OPTIMIZERS = ("cosyne", "cmaes", "openai_es")
TASKS = ("mountain_car", "acrobot")
#: ``cells.csv``'s columns (the issue's first eight, then what the figure needs)
CELL_COLUMNS = ("task", "rule", "optimizer", "seed", "evaluations", "train_fitness", "test_median", "command",
                "evaluations_gen0", "test_median_gen0", "n_weights", "evolution_trials", "generations", "population",
                "test_trials", "test_episodes", "wall_s", "run")
CURVE_COLUMNS = ("task", "rule", "optimizer", "seed", "trial", "generation", "evaluations", "trial_evaluations", "best_ever")
_DROP = ("hydra.", "hydra/", "+experiment=families", "evaluation.progress=", "threads=", "task=", "rule=", "optimizer=",
         "seed=")


def cell_command(run_dir: Path, task: str, rule: str, optimizer: str, seed: int) -> str:
    """``plasticrl +experiment=families task=.. rule=.. optimizer=.. seed=..`` with the run's other overrides
    (``.hydra/overrides.yaml``: the budget) and its folder (the preset is a sweep: a single cell needs
    ``hydra.mode=RUN`` and its run directory)."""
    path = Path(run_dir) / ".hydra" / "overrides.yaml"
    extra = []
    if path.exists():
        from omegaconf import OmegaConf

        extra = [str(o) for o in OmegaConf.load(path) if not str(o).startswith(_DROP)]
    return " ".join(["plasticrl", "+experiment=families", f"task={task}", f"rule={rule}", f"optimizer={optimizer}",
                     f"seed={seed}", *extra, "hydra.mode=RUN", f"hydra.run.dir={run_dir}"])


def _test_median(online: pd.DataFrame, agent: str, last: int) -> float:
    rows = online[online["agent"].astype(str) == agent]
    return float(per_trial_means(rows, last)["mean_return"].median()) if len(rows) else float("nan")


def summarise_cell(run_dir: Path, task: str, rule: str, optimizer: str, seed: int) -> tuple[dict, pd.DataFrame] | None:
    """The cell's row and its training curve (best-ever fitness against cumulative evaluations, per evolutionary
    trial), or None while the cell has not finished."""
    import json

    from omegaconf import OmegaConf

    d = Path(run_dir)
    if not ((d / "online.parquet").exists() and (d / "evolution.parquet").exists() and (d / "rule_final.json").exists()):
        return None
    cfg = OmegaConf.load(d / ".hydra" / "config.yaml") if (d / ".hydra" / "config.yaml").exists() else None
    last = int(cfg.evaluation.last) if cfg is not None else 200
    evo, online = read_table(d / "evolution.parquet"), read_table(d / "online.parquet")
    final = json.loads((d / "rule_final.json").read_text())
    evo = evo.sort_values(["trial", "generation"])
    n_trials = int(evo["trial"].nunique())
    g0 = evo[evo["generation"] == 0]
    row = dict(task=task, rule=rule, optimizer=optimizer, seed=int(seed), evaluations=int(evo["evaluations"].sum()),
               train_fitness=float(final["fitness"]), test_median=_test_median(online, "rule_final", last),
               command=cell_command(d, task, rule, optimizer, seed), evaluations_gen0=int(g0["evaluations"].sum()),
               test_median_gen0=_test_median(online, "rule_gen0", last), n_weights=len(final["weights"]),
               evolution_trials=n_trials, generations=int(evo["generation"].max()) + 1,
               population=int(g0["evaluations"].iloc[0]),  # every optimiser here evaluates its population per generation
               test_trials=int(online[online["agent"].astype(str) == "rule_final"]["trial"].nunique()),
               test_episodes=int(online["episode"].max()) + 1, wall_s=float(evo["wall_s"].sum()),
               run=str(online["run"].astype(str).iloc[0]))
    # the trials run one after another: the curve's x is the evaluations spent so far in the whole cell
    curve = evo[["trial", "generation", "evaluations", "best_ever"]].copy()
    curve["trial_evaluations"] = curve.groupby("trial")["evaluations"].cumsum()
    curve["evaluations"] = curve["evaluations"].cumsum()
    curve["best_ever"] = curve.groupby("trial")["best_ever"].cummax()
    for k, v in (("task", task), ("rule", rule), ("optimizer", optimizer), ("seed", int(seed))):
        curve[k] = v
    return row, curve[list(CURVE_COLUMNS)]


def collect(root: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every finished cell under ``root`` (``<task>/<rule>/<optimizer>/s<seed>/``): ``(cells, curves)``."""
    rows, curves = [], []
    for online in sorted(Path(root).glob("*/*/*/s*/online.parquet")):
        d = online.parent
        got = summarise_cell(d, d.parent.parent.parent.name, d.parent.parent.name, d.parent.name, int(d.name[1:]))
        if got is not None:
            rows.append(got[0])
            curves.append(got[1])
    cells = pd.DataFrame(rows, columns=list(CELL_COLUMNS))
    order = {n: i for i, n in enumerate(TASKS + RULES + OPTIMIZERS)}
    if len(cells):
        cells = cells.sort_values(["task", "rule", "optimizer", "seed"], key=lambda s: s if s.name == "seed" else s.map(order))
    curves = pd.concat(curves, ignore_index=True) if curves else pd.DataFrame(columns=list(CURVE_COLUMNS))
    return cells.reset_index(drop=True), curves


def _spread(values: pd.Series) -> str:
    v = values.dropna()
    if not len(v):
        return "-"
    if len(v) == 1:
        return format_number(float(v.iloc[0]))
    return f"{format_number(float(v.median()))} [{format_number(float(v.min()))}, {format_number(float(v.max()))}]"


def families_table(cells: pd.DataFrame, column: str = "test_median") -> str:
    """Per task: rule (rows) x optimiser (columns), ``column``'s median [min, max] over seeds (n seeds noted)."""
    parts = []
    for task in [t for t in TASKS if t in set(cells["task"])]:
        sub = cells[cells["task"] == task]
        head = ["rule"] + [o for o in OPTIMIZERS if o in set(sub["optimizer"])]
        rows = []
        for rule in [r for r in RULES if r in set(sub["rule"])]:
            r = sub[sub["rule"] == rule]
            rows.append([rule] + [_spread(r[r["optimizer"] == o][column]) + f" (n={int((r['optimizer'] == o).sum())})"
                                  for o in head[1:]])
        parts.append(f"**{task}**\n\n" + to_markdown(pd.DataFrame(rows, columns=head)))
    return "\n\n".join(parts)


def rule_tests(cells: pd.DataFrame) -> str:
    """Per task: Eq. 3 against each linear rule, one observation per run (a run's test median), Mann–Whitney U
    two-sided, over every optimiser's runs pooled and per optimiser. ``U_eq3`` near ``n_eq3 * n_other`` means Eq. 3
    is higher."""
    from plasticrl.analysis.stats import mann_whitney

    rows = []
    for task in [t for t in TASKS if t in set(cells["task"])]:
        sub = cells[cells["task"] == task]
        eq3 = sub[sub["rule"] == "eq3"]
        for rule in [r for r in RULES[1:] if r in set(sub["rule"])]:
            other = sub[sub["rule"] == rule]
            for opt in ("all",) + tuple(o for o in OPTIMIZERS if o in set(sub["optimizer"])):
                a = eq3 if opt == "all" else eq3[eq3["optimizer"] == opt]
                b = other if opt == "all" else other[other["optimizer"] == opt]
                u, p = mann_whitney(a["test_median"], b["test_median"])
                rows.append({"task": task, "eq3 vs": rule, "optimizer": opt, "runs": f"{len(a)} vs {len(b)}",
                             "eq3 median": format_number(float(a["test_median"].median())) if len(a) else "-",
                             "other median": format_number(float(b["test_median"].median())) if len(b) else "-",
                             "U_eq3": "-" if np.isnan(u) else f"{u:g}", "p": "-" if np.isnan(p) else f"{p:.3g}"})
    return to_markdown(pd.DataFrame(rows))


def evaluations_to_best(curves: pd.DataFrame) -> pd.DataFrame:
    """Per cell and evolutionary trial: the evaluations (within the trial) at which its best-ever fitness first
    reached the trial's final best."""
    out = []
    for key, g in curves.groupby(["task", "rule", "optimizer", "seed", "trial"]):
        g = g.sort_values("generation")
        hit = g["trial_evaluations"][g["best_ever"].to_numpy() >= g["best_ever"].max()].iloc[0]
        out.append(dict(zip(["task", "rule", "optimizer", "seed", "trial"], key), evaluations_to_best=int(hit),
                        best=float(g["best_ever"].max())))
    return pd.DataFrame(out)


def optimiser_table(cells: pd.DataFrame, curves: pd.DataFrame) -> str:
    """Per task and optimiser, over every rule and seed: the test median's median [min, max], how many runs beat the
    task's gen-0 level of the same run, and the median evaluations a trial needed to reach its own best."""
    ev = evaluations_to_best(curves) if len(curves) else pd.DataFrame(columns=["task", "optimizer", "evaluations_to_best"])
    rows = []
    for task in [t for t in TASKS if t in set(cells["task"])]:
        for opt in [o for o in OPTIMIZERS if o in set(cells["optimizer"])]:
            c = cells[(cells["task"] == task) & (cells["optimizer"] == opt)]
            e = ev[(ev["task"] == task) & (ev["optimizer"] == opt)]
            rows.append({"task": task, "optimizer": opt, "runs": len(c), "test median over runs": _spread(c["test_median"]),
                         "runs improved on gen 0": f"{int((c['test_median'] > c['test_median_gen0']).sum())}/{len(c)}",
                         "evaluations to a trial's best (median)": f"{float(e['evaluations_to_best'].median()):.0f}" if len(e) else "-"})
    return to_markdown(pd.DataFrame(rows))


def budget_line(cells: pd.DataFrame) -> str:
    """What the committed cells ran: budget per cell against the paper's 10 x 100 x 200 and 30 x 1000."""
    if not len(cells):
        return "no cells"
    b = cells[["evolution_trials", "generations", "population", "test_trials", "test_episodes"]].drop_duplicates()
    parts = []
    for _, r in b.iterrows():
        ev = int(r.evolution_trials * r.generations * r.population)
        parts.append(f"{int(r.evolution_trials)} trials x {int(r.generations)} generations x population {int(r.population)} = "
                     f"{ev:,} fitness evaluations per cell ({100 * ev / 200_000:.3g}% of the paper's 10 x 100 x 200 = 200,000), "
                     f"tested {int(r.test_trials)} x {int(r.test_episodes)}")
    seeds = sorted(set(int(s) for s in cells["seed"]))
    return "; ".join(parts) + f"; {len(cells)} cells, seeds {', '.join(map(str, seeds))}"


def figure(cells: pd.DataFrame, curves: pd.DataFrame, path: Path) -> Path:
    """Per task, two panels: test return (median over seeds of each cell's test median) at generation 0's
    evaluations and at the end, per rule (colour) and optimiser (line style); and the training curves (median
    over seeds of the best fitness found so far in the cell against the evaluations it spent)."""
    from plasticrl.report.figures import new_figure, save_figure

    tasks = [t for t in TASKS if t in set(cells["task"])]
    fig = new_figure((11, 4.2 * max(1, len(tasks))))
    colours = dict(zip(RULES, ("black", "tab:blue", "tab:orange", "tab:green")))
    styles = dict(zip(OPTIMIZERS, ("-", "--", ":")))
    for i, task in enumerate(tasks):
        ax_t = fig.add_subplot(len(tasks), 2, 2 * i + 1)
        ax_c = fig.add_subplot(len(tasks), 2, 2 * i + 2)
        for (rule, opt), g in cells[cells["task"] == task].groupby(["rule", "optimizer"]):
            x = [g["evaluations_gen0"].median(), g["evaluations"].median()]
            y = [g["test_median_gen0"].median(), g["test_median"].median()]
            ax_t.plot(x, y, marker="o", color=colours.get(rule), linestyle=styles.get(opt), label=f"{rule} / {opt}")
            c = curves[(curves["task"] == task) & (curves["rule"] == rule) & (curves["optimizer"] == opt)]
            if len(c):  # the best fitness found so far in the cell (all its trials), median over seeds
                c = c.sort_values(["seed", "evaluations"]).assign(best=lambda d: d.groupby("seed")["best_ever"].cummax())
                m = c.groupby("evaluations")["best"].median()
                ax_c.plot(m.index, m.to_numpy(), color=colours.get(rule), linestyle=styles.get(opt), lw=1)
        ax_t.set_xscale("log")
        ax_t.set_xlabel("fitness evaluations (log)")
        ax_t.set_ylabel("test return (median of test medians)")
        ax_t.set_title(f"{task}: tested rules (gen 0 best, final best)", fontsize=9)
        ax_c.set_xlabel("fitness evaluations")
        ax_c.set_ylabel("training fitness (best found so far)")
        ax_c.set_title(f"{task}: training", fontsize=9)
        if i == 0:
            ax_t.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    return save_figure(fig, path)


def write_families(root: Path, out: Path) -> Path:
    """``cells.csv`` and ``curves.csv`` of the cells under ``root``, into ``out``; returns the cells' path."""
    cells, curves = collect(root)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(cells, out / "cells.csv", index=False, float_format="%.6g")
    write_csv(curves, out / "curves.csv", index=False, float_format="%.6g")
    return out / "cells.csv"


def cells_of(results: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The committed summaries ``docs/results/families/{cells,curves}.csv``."""
    d = Path(results) / "families"
    return pd.read_csv(d / "cells.csv"), pd.read_csv(d / "curves.csv")


#: The generated blocks of docs/families.md (plasticrl.report.docs draws them from the committed summaries)
GENERATED = {
    "families/budget": lambda res: budget_line(cells_of(res)[0]),
    "families/table": lambda res: families_table(cells_of(res)[0]),
    "families/train": lambda res: families_table(cells_of(res)[0], "train_fitness"),
    "families/tests": lambda res: rule_tests(cells_of(res)[0]),
    "families/optimisers": lambda res: optimiser_table(*cells_of(res)),
}

__all__ = ["GENERATED", "collect", "families_table", "figure", "optimiser_table", "rule_tests", "summarise_cell",
           "write_families"]
