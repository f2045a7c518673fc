"""The report of the transfer matrix and of the multi-task ("general") rules.

Sections 1 and 5 of the paper ask whether rules transfer between domains and whether a rule trained on
several domains can be general. The agents ``agents/transfer.py`` and ``agents/general.py`` write the
tables; this module turns them into ``report.md`` and a heatmap (it imports no agent). Every number is
the Table 2 measure (mean over trials of each trial's mean return over its last N episodes, Section 4)
and its normalised value, :mod:`plasticrl.analysis.scale` (0 = Table 2's Gen 0 level, 1 = the task's best
known level).

* :func:`write_transfer_report`: the transfer matrix as a table and a heatmap (``transfer.png``);
* :func:`write_general_report`: the general rule on each task beside the task-specific rule (a transfer
  table, ``general.compare``) and Table 2; the held-out task beside its Gen 0 level; the heatmap;
* :func:`write_study_report`: one report over several run folders (the transfer run, the general run
  and the leave-one-out runs) plus CSV summaries; ``python -m plasticrl.report general DIR... --out OUT``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from plasticrl.analysis import paper
from plasticrl.analysis.scale import NORMALISED_TASKS
from plasticrl.report.common import header, write_csv, write_markdown
from plasticrl.report.figures import new_figure, save_figure
from plasticrl.report.tables import format_number, ordered, to_markdown

#: "Within 10% (normalised)": the general rule's normalised value at most this far below the task-specific one.
WITHIN = 0.10

DEFINITION = (
    "normalised = (R - floor) / (ceiling - floor), R the Table 2 measure; floor = the task's Gen 0 level "
    "(Table 2: mountain car -158.0, acrobot -179.9, cart pole 457.4, NS mountain car -730.2); ceiling = its best "
    "known level (mountain car -101, Table 1's optimum; acrobot -67.8 and NS -219.8, Table 2's best; cart pole "
    "the step cap in force, 100k unless capped). 0 = the paper's Gen 0, 1 = the best known; negative = worse than Gen 0."
)


def _tasks(values) -> list[str]:
    return ordered(values, NORMALISED_TASKS)


def _rows(values) -> list[str]:
    """Rule rows: the task-specific rules in the paper's order, then the others (general, extras)."""
    return ordered(values, NORMALISED_TASKS)


def pivot(df: pd.DataFrame, value: str = "normalised") -> pd.DataFrame:
    """``rule_task`` x ``test_task`` table of ``value`` (rows and columns in the paper's order)."""
    p = df.pivot_table(index="rule_task", columns="test_task", values=value, aggfunc="mean", observed=True)
    return p.reindex(index=_rows(p.index), columns=_tasks(p.columns))


def matrix_markdown(df: pd.DataFrame) -> str:
    """The matrix as Markdown: each cell ``return (normalised)``, each row with its rule's source."""
    ret, norm = pivot(df, "mean_return"), pivot(df, "normalised")
    src = df.groupby("rule_task", observed=True)["rule_source"].first()
    out = pd.DataFrame({"rule": list(ret.index), "source": [str(src.get(r, "")) for r in ret.index]})
    for task in ret.columns:
        out[paper.task_label(task)] = [
            "" if math.isnan(ret.loc[r, task]) else f"{format_number(ret.loc[r, task], compact=True)} ({norm.loc[r, task]:.2f})"
            for r in ret.index]
    return to_markdown(out)


def heatmap(df: pd.DataFrame, path, title: str = "Transfer matrix (normalised; 0 = Gen 0 level, 1 = best known)") -> Path:
    """Heatmap of the normalised matrix (colours clipped to [-1, 1]; each cell printed with its value)."""
    norm = pivot(df, "normalised")
    ret = pivot(df, "mean_return")
    n_r, n_c = norm.shape
    fig = new_figure((2.0 + 1.9 * n_c, 1.4 + 0.7 * n_r))
    ax = fig.add_subplot(1, 1, 1)
    im = ax.imshow(np.clip(norm.to_numpy(dtype=float), -1, 1), cmap="RdYlGn", vmin=-1, vmax=1, aspect="auto")
    for i in range(n_r):
        for j in range(n_c):
            v = norm.iat[i, j]
            if not math.isnan(v):
                ax.text(j, i, f"{v:.2f}\n({format_number(ret.iat[i, j], compact=True)})", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(n_c), [paper.task_label(t) for t in norm.columns], fontsize=8)
    src = df.groupby("rule_task", observed=True)["rule_source"].first()
    names = [(paper.task_label(r) if r in NORMALISED_TASKS else r) + (" (Table 4)" if src.get(r) == "table4" else "") for r in norm.index]
    ax.set_yticks(range(n_r), names, fontsize=8)
    ax.set_xlabel("test task")
    ax.set_ylabel("rule (trained on)")
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, shrink=0.8)
    return save_figure(fig, path)


def _header(title: str, meta: Mapping) -> list[str]:
    return header(title, meta) + ["## Normalisation", "", DEFINITION, ""]


def write_transfer_report(out_dir, df: pd.DataFrame, meta: Mapping | None = None) -> Path:
    """``report.md`` and ``transfer.png`` for a transfer matrix (a ``transfer.parquet`` frame)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    heatmap(df, out / "transfer.png")
    lines = _header("Transfer matrix: every rule tested on every task", dict(meta or {}))
    lines += ["## Transfer matrix", "",
              "Rows: the rule (the task it was evolved on, or its label); columns: the test task. Each cell: the "
              "Table 2 measure (mean over trials of each trial's mean return over its last N episodes) and, in "
              "brackets, its normalised value. `table4` marks Table 4's published rule used where no evolved rule "
              "file was found.", "", matrix_markdown(df), "", "![Transfer matrix](transfer.png)", ""]
    diag = df[df["rule_task"].astype(str) == df["test_task"].astype(str)]
    off = df[(df["rule_task"].astype(str) != df["test_task"].astype(str)) & df["rule_task"].astype(str).isin(NORMALISED_TASKS)]
    if not diag.empty and not off.empty:
        lines += [f"Mean normalised value on the rule's own task: {diag['normalised'].mean():.3f}; on the other tasks: "
                  f"{off['normalised'].mean():.3f} (Section 5 expects task-specific rules to transfer badly).", ""]
    return write_markdown(out / "report.md", lines)


def comparison(general: pd.DataFrame, compare: pd.DataFrame | None = None, within: float = WITHIN) -> pd.DataFrame:
    """Per test task: the general rules' results beside the task-specific rule (the diagonal of
    ``compare``) and Table 2; ``gap`` = specific - general (normalised), ``within`` = gap <= ``within``."""
    rows = []
    g = general.assign(rule_task=general["rule_task"].astype(str), test_task=general["test_task"].astype(str))
    for task in _tasks(g["test_task"].unique()):
        here = g[g["test_task"] == task]
        final = here[here["rule_task"] == "general_final"]
        gen0 = here[here["rule_task"] == "general_gen0"]
        row = {"task": task,
               "trained": bool(final["trained"].iloc[0]) if "trained" in final and len(final) else True,
               "general_final": float(final["mean_return"].iloc[0]) if len(final) else math.nan,
               "general_final_norm": float(final["normalised"].iloc[0]) if len(final) else math.nan,
               "general_gen0": float(gen0["mean_return"].iloc[0]) if len(gen0) else math.nan,
               "general_gen0_norm": float(gen0["normalised"].iloc[0]) if len(gen0) else math.nan,
               "specific": math.nan, "specific_norm": math.nan, "specific_source": ""}
        if compare is not None:
            c = compare[(compare["rule_task"].astype(str) == task) & (compare["test_task"].astype(str) == task)]
            if len(c):
                row.update(specific=float(c["mean_return"].iloc[0]), specific_norm=float(c["normalised"].iloc[0]),
                           specific_source=str(c["rule_source"].iloc[0]))
        row["gap"] = row["specific_norm"] - row["general_final_norm"]
        row["within"] = bool(row["gap"] <= within) if not math.isnan(row["gap"]) else None
        row["above_gen0"] = bool(row["general_final_norm"] > 0) if not math.isnan(row["general_final_norm"]) else None
        row["paper_gen0"] = paper.TABLE2[task]["rule_gen0"]
        row["paper_gen100"] = paper.TABLE2[task]["rule_final"]
        rows.append(row)
    return pd.DataFrame(rows)


def _comparison_markdown(comp: pd.DataFrame) -> str:
    def yes(v):
        return "" if v is None or (isinstance(v, float) and math.isnan(v)) else ("yes" if v else "no")

    out = pd.DataFrame({
        "task": [paper.task_label(t) for t in comp["task"]],
        "trained on": ["yes" if t else "held out" for t in comp["trained"]],
        "general (best found)": comp["general_final"], "normalised": comp["general_final_norm"],
        "general (Gen 0)": comp["general_gen0"], "Gen 0 normalised": comp["general_gen0_norm"],
        "task-specific rule": comp["specific"], "its normalised": comp["specific_norm"],
        "gap (specific - general)": comp["gap"], f"within {100 * WITHIN:.0f}%": [yes(v) for v in comp["within"]],
        "above Gen 0": [yes(v) for v in comp["above_gen0"]],
        "paper Gen 0": comp["paper_gen0"], "paper Gen 100": comp["paper_gen100"],
    })
    fmt3 = lambda v: "" if v is None or math.isnan(v) else f"{v:.3f}"  # noqa: E731
    return to_markdown(out, compact=True, formats={c: fmt3 for c in ("normalised", "Gen 0 normalised", "its normalised", "gap (specific - general)")})


def _leave_one_out_lines(comp: pd.DataFrame) -> list[str]:
    held = comp[~comp["trained"]]
    lines = []
    for r in held.itertuples():
        verdict = "above" if r.general_final_norm > 0 else "not above"
        lines.append(f"- **{paper.task_label(r.task)}** (held out): the rule evolved on the other tasks scores "
                     f"{format_number(r.general_final, compact=True)} (normalised {r.general_final_norm:.3f}), {verdict} the task's "
                     f"Gen 0 level ({format_number(r.paper_gen0, compact=True)}, Table 2; normalised 0).")
    return lines


def write_general_report(out_dir, df: pd.DataFrame, meta: Mapping | None = None, compare: pd.DataFrame | None = None,
                         evolution: pd.DataFrame | None = None) -> Path:
    """``report.md`` (and ``general.png``) of one general run: ``df`` is its ``general.parquet``, ``compare``
    a transfer table whose diagonal holds the task-specific rules."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    meta = dict(meta or {})
    comp = comparison(df, compare)
    held = [t for t, tr in zip(comp["task"], comp["trained"]) if not tr]
    title = "A general rule" + (f", {paper.task_label(held[0])} held out" if held else "") + ": one rule evolved on several tasks"
    lines = _header(title, meta)
    if evolution is not None and not evolution.empty:
        last = evolution.sort_values(["trial", "generation"]).groupby("trial").tail(1)
        lines += ["## Training", "",
                  f"{evolution['trial'].nunique()} evolutionary trial(s) x {int(evolution['generation'].max()) + 1} generations; "
                  f"fitness = mean over the training tasks of the normalised Section 3.5 fitness. Best found per trial: "
                  + ", ".join(f"{v:.3f}" for v in last["best_ever"]) + "; "
                  f"training wall time {evolution['wall_s'].sum():.1f} s.", ""]
        norm_cols = [c for c in evolution.columns if c.startswith("norm_")]
        if norm_cols:
            tail = evolution.sort_values(["trial", "generation"]).tail(1)
            lines += ["Normalised fitness of the last generation's best row, per training task: "
                      + ", ".join(f"{paper.task_label(c[5:])} {tail[c].iloc[0]:.3f}" for c in norm_cols) + ".", ""]
    lines += ["## The general rule on each task", "",
              "The best rule found (\"general (best found)\") and generation 0's best, each tested on every task, beside the "
              "task-specific rule of the same task (the diagonal of the transfer table given as `general.compare`) and "
              f"Table 2. Goal: within {100 * WITHIN:.0f}% (normalised) of the task-specific rule, and above Gen 0 (normalised > 0).", "",
              _comparison_markdown(comp)]
    if compare is None:
        lines += ["(No transfer table given: run `plasticrl +experiment=transfer` and pass its transfer.parquet as `general.compare`.)", ""]
    if held:
        lines += ["## Leave-one-out", "", *_leave_one_out_lines(comp), ""]
    mat = df if compare is None else pd.concat([compare[list(compare.columns.intersection(df.columns))], df[df["rule_task"].astype(str) == "general_final"]],
                                               ignore_index=True)
    heatmap(mat, out / "general.png", title="Normalised results (0 = Gen 0 level, 1 = best known)")
    lines += ["## Matrix", "", matrix_markdown(mat), "", "![Normalised results](general.png)", ""]
    return write_markdown(out / "report.md", lines)


# --------------------------------------------------------------------------- several runs


def _read(path: Path) -> dict:
    run = json.loads((path.parent / "run.json").read_text()) if (path.parent / "run.json").exists() else {}
    return {"dir": path.parent, "df": pd.read_parquet(path), "meta": run}


def find_runs(run_dirs: Iterable) -> tuple[list[dict], list[dict]]:
    """The transfer runs and the general runs under ``run_dirs`` (their ``transfer.parquet`` / ``general.parquet``)."""
    transfer, general = [], []
    for d in map(Path, run_dirs):
        transfer += [_read(p) for p in sorted(d.rglob("transfer.parquet"))]
        general += [_read(p) for p in sorted(d.rglob("general.parquet"))]
    return transfer, general


def leave_one_out(general_runs: list[dict]) -> pd.DataFrame:
    """One row per leave-one-out run: the held-out task, the rule's result there, its Gen 0 level."""
    rows = []
    for r in general_runs:
        df = r["df"]
        final = df[df["rule_task"].astype(str) == "general_final"]
        held = final[final["holdout"]]
        if held.empty:
            continue
        h = held.iloc[0]
        trained = final[final["trained"]]
        rows.append({"held_out": str(h["test_task"]), "mean_return": float(h["mean_return"]), "normalised": float(h["normalised"]),
                     "paper_gen0": paper.TABLE2[str(h["test_task"])]["rule_gen0"], "above_gen0": bool(h["normalised"] > 0),
                     "trained_mean_normalised": float(trained["normalised"].mean()),
                     "train_s": r["meta"].get("train_s"), "test_s": r["meta"].get("test_s"), "dir": str(r["dir"])})
    return pd.DataFrame(rows)


def write_study_report(run_dirs: Iterable, out_dir, meta: Mapping | None = None, figures: bool = True) -> Path:
    """One report over a transfer run, a general run and leave-one-out runs; also ``transfer.csv``,
    ``general.csv`` (with the comparison) and ``leave_one_out.csv`` in ``out_dir`` (``figures=False``:
    no heatmap, e.g. for a small committed summary)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    transfer, general = find_runs(run_dirs)
    lines = _header("Transfer, a general rule and leave-one-out", dict(meta or {}))
    compare = None
    if transfer:
        compare = pd.concat([t["df"] for t in transfer], ignore_index=True)
        write_csv(compare, out / "transfer.csv", index=False, float_format="%.4f")
        lines += ["## Transfer matrix", "", matrix_markdown(compare), ""]
        if figures:
            heatmap(compare, out / "transfer.png")
            lines += ["![Transfer matrix](transfer.png)", ""]
    full = [g for g in general if not g["df"]["holdout"].any()]
    if full:
        g = full[0]
        comp = comparison(g["df"], compare)
        write_csv(comp, out / "general.csv", index=False, float_format="%.4f")
        lines += ["## The general rule on each task", "", f"Run: `{g['dir']}`.", "", _comparison_markdown(comp)]
        reached = comp["within"].dropna()
        if len(reached):
            lines += [f"Within {100 * WITHIN:.0f}% (normalised) of the task-specific rule on {int(reached.sum())} of {len(reached)} tasks; "
                      f"largest gap {comp['gap'].max():.3f}.", ""]
    loo = leave_one_out(general)
    if not loo.empty:
        write_csv(loo, out / "leave_one_out.csv", index=False, float_format="%.4f")
        show = pd.DataFrame({"held-out task": [paper.task_label(t) for t in loo["held_out"]], "return": loo["mean_return"],
                             "normalised": loo["normalised"], "paper Gen 0": loo["paper_gen0"],
                             "above Gen 0": ["yes" if v else "no" for v in loo["above_gen0"]],
                             "mean normalised on the trained tasks": loo["trained_mean_normalised"]})
        lines += ["## Leave-one-out", "", "Each row: a rule evolved on the other three tasks, tested on the held-out one.", "",
                  to_markdown(show, compact=True, formats={"normalised": lambda v: f"{v:.3f}", "mean normalised on the trained tasks": lambda v: f"{v:.3f}"}),
                  f"Above its Gen 0 level on {int(loo['above_gen0'].sum())} of {len(loo)} held-out tasks.", ""]
    return write_markdown(out / "report.md", lines)
