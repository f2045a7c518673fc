"""The Markdown report: tables, figures, provenance, and a short comparison with the paper.

:func:`write_report` turns in-memory tables into ``report.md`` plus PNG
figures and parquet tables in one folder; :func:`redraw` does the same from
the parquet files earlier runs left on disk, without simulating anything.

Files written into ``out_dir``:

* ``report.md``;
* ``figure1.png`` (if there are online or evolution rows), ``figure2a.png``
  (if the online table has ``ns_mountain_car``), ``figure2b.png`` (if a
  generalisation table is given);
* ``table2.parquet``, ``per_trial_means.parquet``, from :func:`redraw` ``table2.csv`` (one row per cell with
  its reading and budget: :func:`table2_csv`), ``table2_seeds.csv`` (each run's value: :func:`table2_seeds`) and,
  where the runs logged their parts' wall times (``parts.csv``
  of ``agent=reproduce``), ``cost.csv`` (:func:`part_costs`); with a Table 1 input,
  ``table1_comparison.parquet`` (names differ from the inputs so a report
  written inside a run folder never shadows them in a later :func:`redraw`).
"""

from __future__ import annotations

import glob
import math
import time
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from plasticrl.errors import ConfigError

from plasticrl.analysis import paper
from plasticrl.report import figures
from plasticrl.runtime.io import PARTS_LOG, read_parts_log, write_parquet
from plasticrl.analysis.stats import RUN_COLUMNS, run_values
from plasticrl.runtime.provenance import NUMERIC_FIELDS, PROVENANCE_LOG, git_commit, read_provenance, software_versions
from plasticrl.report.common import duration, gap as relative_gap, header, write_csv, write_markdown
from plasticrl.analysis.stats import per_trial_means
from plasticrl.report.tables import (
    categorise,
    generation_labels,
    format_number,
    format_p,
    format_spread,
    table1_view,
    table2,
    table2_long,
    rule_vs_sarsa,
    to_markdown,
)

#: Relative tolerance for "matches the paper" in the per-task paragraphs.
MATCH_TOLERANCE = 0.05

#: Input file names :func:`redraw` looks for, by role.
INPUT_FILES: dict[str, tuple[str, ...]] = {
    "online": ("online.parquet",),
    "evolution": ("evolution.parquet",),
    "table1": ("table1.parquet",),
    "generalisation": ("generalisation.parquet", "generalization.parquet"),
}

# --------------------------------------------------------------------------- sections


def _table2_display(long: pd.DataFrame) -> pd.DataFrame:
    """Table 2, long: one line per (task, agent), ours as median [min, max] over runs, the paper's beside it."""
    return pd.DataFrame({
        "Domain": [paper.task_label(t) for t in long["task"].astype(str)],
        "Agent": long["label"].astype(str).to_numpy(),
        "N": long["window"].astype(int).to_numpy(),
        "runs": long["runs"].astype(int).to_numpy(),
        "ours: median [min, max]": [format_spread(r["median"], r["min"], r["max"], int(r["runs"])) for _, r in long.iterrows()],
        "paper": [format_number(v, compact=True) for v in long["paper"]],
        "gap": ["" if math.isnan(g) else f"{100 * g:+.1f}%" for g in long["gap"]],
    })


def _tests_display(tests: pd.DataFrame) -> pd.DataFrame:
    """The U-tests: direction and effect size, the per-run p (primary) and the pooled-episode p (the paper's reading)."""
    def effect(r):
        e = format_number(r["effect"], decimals=2)
        return e if int(r["runs"]) == 1 else f"{e} [{format_number(r['effect_min'], decimals=2)}, {format_number(r['effect_max'], decimals=2)}]"

    return pd.DataFrame({
        "Domain": [paper.task_label(t) for t in tests["task"].astype(str)],
        "Rule vs": [paper.agent_label(a) for a in tests["sarsa"].astype(str)],
        "runs": tests["runs"].astype(int).to_numpy(),
        "ours": [format_number(v, compact=True) for v in tests["ours"]],
        "SARSA": [format_number(v, compact=True) for v in tests["sarsa_value"]],
        "direction (p < 0.001, per run)": tests["direction"].astype(str).to_numpy(),
        "effect r": [effect(r) for _, r in tests.iterrows()],
        "p per run (trial means)": [format_p(p) for p in tests["p_runs"]],
        "p pooled episodes (paper's reading)": [format_p(p) for p in tests["p_pooled"]],
    })


def _table1_display(t1: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame({
        "Domain": [paper.task_label(d) for d in t1["domain"].astype(str)],
        "level": t1["level"].astype(str).to_numpy(),
        "p": t1["p"].to_numpy(),
        "SARSA best (ours)": t1["sarsa_best"].to_numpy(),
        "paper": t1["paper"].to_numpy(),
        "exact optimum": t1["exact_optimum"].to_numpy(),
    })


def _p_relation(p: float) -> str:
    text = format_p(p)
    return text.replace("<", "< ") if text.startswith("<") else f"= {text}"


def task_summaries(long: pd.DataFrame, tests: pd.DataFrame | None = None, tolerance: float = MATCH_TOLERANCE) -> list[str]:
    """One paragraph per task: which cells (median over runs) are within ``tolerance`` of the paper, and
    the direction of each U-test of the evolved rule against SARSA (from :func:`tables.rule_vs_sarsa`)."""
    paragraphs = []
    for task in long["task"].astype(str).unique():
        rows = long[long["task"].astype(str) == task]
        match, differ, unpublished = [], [], []
        for _, row in rows.iterrows():
            ours, theirs = float(row["median"]), float(row["paper"])
            runs = int(row["runs"])
            text = f"{row['label']} {format_number(ours, compact=True)}" + (f" (median of {runs} runs)" if runs > 1 else "")
            gap = abs(relative_gap(ours, theirs))
            if math.isnan(gap):
                unpublished.append(text)
            elif gap <= tolerance:
                match.append(f"{text} vs {format_number(theirs, compact=True)}")
            else:
                sign = "+" if ours > theirs else "-"
                differ.append(f"{text} vs {format_number(theirs, compact=True)} ({sign}{100 * gap:.0f}%)")
        parts = [f"**{paper.task_label(task)}** (last {int(rows['window'].iloc[0])} episodes)."]
        if match:
            parts.append(f"Within {100 * tolerance:.0f}% of the paper: " + "; ".join(match) + ".")
        if differ:
            parts.append(f"Not within {100 * tolerance:.0f}%: " + "; ".join(differ) + ".")
        if unpublished:
            parts.append("No published value: " + "; ".join(unpublished) + ".")
        if tests is not None and not tests.empty:
            for _, t in tests[tests["task"].astype(str) == task].iterrows():
                parts.append(
                    f"Evolved rule vs {paper.agent_label(str(t['sarsa']))}: {t['direction']} "
                    f"(effect r = {format_number(t['effect'], decimals=2)}; per-run p {_p_relation(t['p_runs'])}"
                    + (f", largest {format_p(t['p_runs_max'])}" if int(t["runs"]) > 1 else "")
                    + f"; the paper's pooled-episode p {_p_relation(t['p_pooled'])})."
                )
        paragraphs.append(" ".join(parts))
    return paragraphs


def _runs_table(online_df: pd.DataFrame, evolution_df: pd.DataFrame | None = None) -> pd.DataFrame:
    """Runs, trials per run and episodes per trial for every (task, agent); a trial is one (seed, run, trial). The
    evolved rule's label names the generations that ran, as in Table 2."""
    df = categorise(online_df)
    runs = [c for c in ("seed", "run") if c in df.columns]
    per_trial = df.groupby(["task", "agent", *runs, "trial"], observed=True)["episode"].size()
    per_run = per_trial.groupby(level=["task", "agent", *runs], observed=True).agg(["size", "max"])
    grouped = per_run.groupby(level=["task", "agent"], observed=True)
    out = pd.DataFrame({"runs": grouped.size(), "trials": grouped["size"].max(), "episodes": grouped["max"].max()}).reset_index()
    labels = generation_labels(online_df, evolution_df)
    return pd.DataFrame({
        "task": [paper.task_label(t) for t in out["task"].astype(str)],
        "agent": [labels.get((t, a), paper.agent_label(a)) for t, a in zip(out["task"].astype(str), out["agent"].astype(str))],
        "runs": out["runs"].astype(int).to_numpy(),
        "trials per run": out["trials"].astype(int).to_numpy(),
        "episodes per trial": out["episodes"].astype(int).to_numpy(),
    })


def _evolution_time(evolution_df: pd.DataFrame) -> pd.DataFrame:
    """Per task: evolutionary trials, generations, evaluations and wall time.

    ``wall_s`` is taken to be the wall-clock seconds of each generation, so a
    trial's time is their sum.
    """
    df = categorise(evolution_df)
    rows = []
    for task, g in df.groupby("task", observed=True):
        per_trial = g.groupby("trial")
        rows.append({
            "task": paper.task_label(str(task)),
            "trials": int(per_trial.ngroups),
            "generations": int(g["generation"].max()) + 1,
            "evaluations": int(g["evaluations"].sum()) if "evaluations" in g else np.nan,
            "wall time (sum)": duration(g["wall_s"].sum()) if "wall_s" in g else "",
        })
    return pd.DataFrame(rows)


def _write_parquet(df: pd.DataFrame, path: Path) -> Path:
    return write_parquet(categorise(df), path)  # atomically


def _schedule_from(df: pd.DataFrame | None, given):
    """The given schedule, else a per-episode ``p`` column of ``df`` if the engine stored one."""
    if given is not None or df is None or "p" not in df.columns:
        return given
    return df.groupby("episode")["p"].first().sort_index().to_numpy()


# --------------------------------------------------------------------------- entry points


def write_report(
    out_dir,
    online_df: pd.DataFrame,
    evolution_df: pd.DataFrame | None = None,
    table1_df: pd.DataFrame | None = None,
    gen_df: pd.DataFrame | None = None,
    p_schedule=None,
    gen_schedule=None,
    meta: Mapping | None = None,
    *,
    samples: str = "episodes",
    costs: pd.DataFrame | None = None,
    machines: pd.DataFrame | None = None,
) -> Path:
    """Write ``report.md``, the figures and the tables into ``out_dir``; return the report's path.

    ``meta`` (the run's budget and settings, e.g. trials, generations,
    episodes, ``wall_s``) is listed verbatim. ``p_schedule`` / ``gen_schedule``
    are the per-episode difficulties shading Figures 2A / 2B. ``samples``
    selects the Mann–Whitney samples of ``table2.parquet``, the wide single-table view
    (see :func:`plasticrl.report.tables.table2`); report.md shows both kinds of test per run.
    """
    started = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    meta = dict(meta or {})

    t2 = table2(online_df, samples=samples)
    _write_parquet(t2, out / "table2.parquet")
    long = table2_long(online_df, evolution_df) if not online_df.empty else pd.DataFrame()
    tests = rule_vs_sarsa(online_df) if not online_df.empty else pd.DataFrame()
    _write_parquet(long, out / "table2_runs.parquet")
    _write_parquet(tests, out / "tests.parquet")
    _write_parquet(per_trial_means(online_df), out / "per_trial_means.parquet")
    t1 = None
    if table1_df is not None:
        t1 = table1_view(table1_df)
        _write_parquet(t1, out / "table1_comparison.parquet")

    figure_links = []
    has_online = not online_df.empty
    if has_online or (evolution_df is not None and not evolution_df.empty):
        figures.figure1(evolution_df, online_df if has_online else None, out / "figure1.png")
        figure_links.append(("Figure 1: evolution (left) and online performance (right)", "figure1.png"))
    ns_rows = online_df[online_df["task"].astype(str) == "ns_mountain_car"] if has_online else online_df
    if not ns_rows.empty:
        figures.figure2a(ns_rows, _schedule_from(ns_rows, p_schedule), out / "figure2a.png")
        figure_links.append(("Figure 2A: NS mountain car, first 1500 episodes", "figure2a.png"))
    if gen_df is not None and not gen_df.empty:
        gen_task = None if gen_df["task"].astype(str).nunique() == 1 else "ns_mountain_car"
        figures.figure2b(gen_df, _schedule_from(gen_df, gen_schedule), out / "figure2b.png", task=gen_task)
        figure_links.append(("Figure 2B: generalisation (E, E-M, M, M-H, H every 10 episodes)", "figure2b.png"))

    lines = header("Toward Nonlinear Local RL Rules through Neuroevolution: reproduction report", meta)
    if has_online:
        lines += ["Online evaluation runs:", "", to_markdown(_runs_table(online_df, evolution_df))]
    if evolution_df is not None and not evolution_df.empty:
        lines += ["Evolution runs (wall time is the sum of per-generation `wall_s`):", "",
                  to_markdown(_evolution_time(evolution_df))]

    lines += ["## Software", ""]
    lines += [f"- {name}: {version}" for name, version in software_versions().items()]
    lines += [f"- git commit: {git_commit() or 'unknown (no git checkout or no commit)'}", ""]
    if machines is not None and not machines.empty:
        one = len(machines) == 1
        lines += ["### What the runs ran on", "",
                  "From each run folder's `provenance.jsonl` (one line per invocation; a resumed run has several). "
                  "`libm` fingerprints the C library's sin/cos/tanh/exp, whose last bits glibc chooses by CPU "
                  "feature; two runs of one config are sure to agree byte for byte only where these columns agree. "
                  + ("Every invocation ran on the same combination." if one else
                     f"**{len(machines)} combinations**: pooled runs may differ for that reason alone."), "",
                  to_markdown(machines.assign(commit=[c[:12] + "+dirty" * c.endswith("+dirty") for c in machines["commit"]]))]

    n_runs = int(long["runs"].max()) if not long.empty else 0
    lines += ["## Table 2: average return per episode per trial over the last episodes", "",
              "One run is one draw of the whole protocol (a seed: training, then testing). For each run, its value "
              "is the mean over its test trials of each trial's mean return over the last N episodes (N = 200; 500 "
              "for the NS mountain car); ours is the median over runs [min, max], beside the paper's value and the "
              f"relative gap of the median (`runs` per cell, {n_runs} at most). The evolved rule's label "
              "names the generations it actually ran (the paper's is Gen 100).", "",
              to_markdown(_table2_display(long))]
    horizon = horizon_table(online_df)
    if not horizon.empty:
        lines += ["### The horizon: the test curve's first episodes, the fitness's window and the last episodes", "",
                  "The evolved rules' test over its first 50 episodes, over the episodes Section 3.5's fitness scores "
                  "(8-10 of 10; all 350 on the NS task) and over Table 2's last episodes (median over runs). A rule "
                  "chosen on the fitness's window may hold it there and drift after it.", "",
                  to_markdown(horizon)]
    if "reading" in online_df.columns:
        prof = online_df.dropna(subset=["reading"]).astype({"task": str, "reading": str}).groupby("task")["reading"].first()
        if len(prof):
            lines += ["\"Per-task profile\" rows: the same protocol under each task's reading closest to the paper "
                      "(`reproduction.profile`, chosen by docs/semantics.md's study; a labelled profile beside the "
                      "uniform default, not the paper's setting): "
                      + "; ".join(f"{paper.task_label(t)}: `+reading={r}`" for t, r in prof.items()) + ".", ""]
    if not tests.empty:
        lines += ["### The evolved rule against SARSA", "",
                  "Two-sided Mann–Whitney U-tests of the best evolved rule against each SARSA variant, run by run. "
                  "Primary: each run's per-trial means (one value per test trial, independent samples); direction "
                  "counts the runs with p < 0.001 each way; effect r is the rank-biserial correlation "
                  "P(ours > SARSA) − P(ours < SARSA) of those means (median [min, max] over runs); p per run is "
                  "the median over runs. The paper's reading: the per-episode returns of the last N episodes pooled "
                  "over all trials (e.g. 30 × 200 values per side), correlated within a trial, so its p-values "
                  "are optimistic (median over runs).", "",
                  to_markdown(_tests_display(tests))]
        floor = float(tests["p_floor"].max())
        if floor >= paper.PAPER_P_BOUND:
            lines += [f"With this many test trials a per-run test cannot reach p < {paper.PAPER_P_BOUND:g}: its smallest "
                      f"possible p (every trial of one side above every trial of the other) is {format_p(floor)}; "
                      "the paper's 30 test trials per side allow it.", ""]
    lines += ["### Comparison with the paper", ""]
    lines += [f"{text}\n" for text in task_summaries(long, tests)] or ["No online results to compare.\n"]

    if t1 is not None:
        lines += ["## Table 1: target performance of the mountain car variants", "",
                  "Best return of SARSA(λ) over all episodes and trials (ours), the paper's Table 1, "
                  "and the exact optimum where the engine computed one.", "",
                  to_markdown(_table1_display(t1))]

    if costs is not None and not costs.empty:
        lines += ["## Cost: wall time per part", "",
                  "Each part's wall time summed over the runs of the command that ran it (`parts.csv` of each task's "
                  f"folder; a resumed part counts every run's share). In all: {duration(costs['wall_s'].sum())}.", "",
                  to_markdown(costs.assign(task=costs["task"].map(paper.task_label), wall=costs["wall_s"].map(duration))
                              .drop(columns="wall_s"))]

    if figure_links:
        lines += ["## Figures", ""]
        for caption, name in figure_links:
            lines += [f"### {caption}", "", f"![{caption}]({name})", ""]

    lines += [f"_Report written in {time.perf_counter() - started:.1f} s._", ""]
    return write_markdown(out / "report.md", lines)


def _expand(run_dirs_or_glob) -> list[Path]:
    entries = [run_dirs_or_glob] if isinstance(run_dirs_or_glob, (str, Path)) else list(run_dirs_or_glob)
    found: list[Path] = []
    for entry in map(str, entries):
        matches = sorted(glob.glob(entry, recursive=True)) if glob.has_magic(entry) else [entry]
        found += [Path(m) for m in matches if Path(m).exists()]
    return list(dict.fromkeys(found))


def find_inputs(run_dirs_or_glob) -> dict[str, list[Path]]:
    """Input parquet files by role (see :data:`INPUT_FILES`) under the given directories / globs.

    Entries may be directories (searched recursively), parquet files (classified
    by name) or glob patterns matching either.
    """
    found: dict[str, list[Path]] = {role: [] for role in INPUT_FILES}
    for root in _expand(run_dirs_or_glob):
        for role, names in INPUT_FILES.items():
            if root.is_file():
                found[role] += [root] if root.name in names else []
            else:  # hidden folders (scratch, the profile's run folders) are never read
                found[role] += [p for name in names for p in sorted(root.rglob(name))
                                if not any(part.startswith(".") for part in p.relative_to(root).parts[:-1])]
    return {role: list(dict.fromkeys(paths)) for role, paths in found.items()}


def read_tables(paths: Iterable[Path]) -> pd.DataFrame | None:
    """Concatenate parquet files (label columns back to categoricals); None if there are none."""
    frames = [pd.read_parquet(p) for p in paths]
    if not frames:
        return None
    frames = [f.astype({c: str for c in f.columns if isinstance(f[c].dtype, pd.CategoricalDtype)}) for f in frames]
    return categorise(pd.concat(frames, ignore_index=True))


#: ``table2.csv``'s columns (one row per Table 2 cell; committed under docs/results/reproduce/<budget>/).
TABLE2_CSV_COLUMNS = ("task", "agent", "reading", "budget", "seeds", "median", "min", "max", "paper", "fitness_window",
                      "first_50")

#: Agents trained by evolution (their budget names trials x generations); the readings touch only rules.
EVOLVED_AGENTS = ("rule_gen0", "rule_final", "rule_profile_gen0", "rule_profile")


def _run_config(table: Path, stop: Path) -> dict:
    """The composed config of the run that wrote ``table``: the nearest ``.hydra/config.yaml`` at or above its
    folder, up to ``stop``, read as YAML data (never code); ``{}`` if none."""
    import yaml

    table, stop = Path(table).resolve(), Path(stop).resolve()
    for folder in [table.parent, *table.parent.parents]:
        cfg = folder / ".hydra" / "config.yaml"
        if cfg.is_file():
            try:
                data = yaml.safe_load(cfg.read_text(encoding="utf-8"))
            except (OSError, yaml.YAMLError) as exc:
                raise ConfigError("report", f"{cfg} is not readable YAML ({type(exc).__name__})") from None
            return data if isinstance(data, dict) else {}
        if folder == stop or stop not in folder.parents:
            break
    return {}


def task_budgets(online_paths: Iterable[Path], evolution_df: pd.DataFrame | None, root: Path) -> dict[str, dict]:
    """task -> ``{"evolved": "10 x 100, cap 100000", "other": "cap 100000"}``: evolutionary trials x generations
    (the most any run of the task ran) and the episode cap of its runs' configs (``task.max_steps``)."""
    caps: dict[str, set] = {}
    for path in online_paths:
        cfg = _run_config(Path(path), Path(root))
        task = (cfg.get("task") or {}) if isinstance(cfg.get("task"), dict) else {}
        if "name" in task and task.get("max_steps") is not None:  # task=gym: null, the env's own limit
            caps.setdefault(str(task["name"]), set()).add(int(task["max_steps"]))
    shape: dict[str, tuple[int, int]] = {}
    if evolution_df is not None and not evolution_df.empty:
        keys = [c for c in ("seed", "run") if c in evolution_df.columns]
        for task, g in evolution_df.assign(task=evolution_df["task"].astype(str)).groupby("task"):
            trials = int(g.groupby(keys, observed=True)["trial"].nunique().max()) if keys else int(g["trial"].nunique())
            shape[task] = (trials, int(g["generation"].max()) + 1)
    out = {}
    for task in set(caps) | set(shape):
        cap = caps.get(task)
        cap_text = f"cap {max(cap)}" if cap and len(cap) == 1 else (f"cap {min(cap)}-{max(cap)}" if cap else "")
        evolved = ", ".join(t for t in (f"{shape[task][0]} x {shape[task][1]}" if task in shape else "", cap_text) if t)
        out[task] = {"evolved": evolved, "other": cap_text}
    return out


#: ``table2_seeds.csv``'s columns: each run's (seed's) Table 2 value, from which ``table2.csv``'s cells are pooled.
TABLE2_SEEDS_COLUMNS = ("task", "agent", "reading", "seed", "run", "trials", "value", "fitness_window", "first_50")


def _readings(online_df: pd.DataFrame):
    """``reading(task, agent)``: the per-task profile's preset for the profile's agents (the online table's
    ``reading`` column), ``default`` for the other rules (the uniform default), ``-`` for SARSA."""
    profile = {}
    if "reading" in online_df.columns:
        rows = online_df.dropna(subset=["reading"]).astype({"task": str, "reading": str})
        profile = rows.groupby("task")["reading"].first().to_dict()
    return lambda task, agent: (profile.get(task, "?") if agent.startswith("rule_profile")
                                else ("-" if agent.startswith("sarsa") else "default"))


def table2_seeds(online_df: pd.DataFrame) -> pd.DataFrame:
    """``table2_seeds.csv`` (:data:`TABLE2_SEEDS_COLUMNS`): one row per (task, agent, run) with that run's Table 2
    value (:func:`plasticrl.analysis.stats.run_values`), so that a committed cell can be compared seed by seed with
    another command's run of the same settings."""
    values = run_values(online_df).astype({"task": str, "agent": str})
    horizons = horizon_values(online_df)
    keys = [c for c in ("task", "agent", *RUN_COLUMNS) if c in values.columns and c in horizons.columns]
    values = values.merge(horizons, on=keys, how="left")
    reading = _readings(online_df)
    values["reading"] = [reading(t, a) for t, a in zip(values["task"], values["agent"])]
    for c in ("seed", "run"):
        if c not in values:
            values[c] = pd.NA
    return values[list(TABLE2_SEEDS_COLUMNS)].sort_values(["task", "agent", "seed"], kind="stable").reset_index(drop=True)


def horizon_values(online_df: pd.DataFrame) -> pd.DataFrame:
    """One row per (task, agent, run): ``fitness_window``, the test's mean return over the episodes Section 3.5's
    fitness scores (:func:`plasticrl.analysis.paper.fitness_window`: episodes 8-10, all 350 on the NS task), and
    ``first_50``, over its first :data:`~plasticrl.analysis.paper.FIRST_EPISODES` episodes (the mean over trials of each
    trial's mean): beside Table 2's last episodes, they show whether the curve drifts after the fitness's horizon."""
    df = online_df.astype({"task": str, "agent": str})
    keys = ["task", "agent", *(c for c in RUN_COLUMNS if c in df.columns)]
    out = []
    for key, g in df.groupby(keys, sort=True, observed=True):
        lo, hi = paper.fitness_window(key[0])
        row = dict(zip(keys, key))
        for name, (a, b) in (("fitness_window", (lo, hi)), ("first_50", (0, paper.FIRST_EPISODES))):
            sel = g[(g["episode"] >= a) & (g["episode"] < b)]
            row[name] = float(sel.groupby("trial")["return"].mean().mean()) if len(sel) else float("nan")
        out.append(row)
    return pd.DataFrame(out, columns=[*keys, "fitness_window", "first_50"])


def horizon_table(online_df: pd.DataFrame) -> pd.DataFrame:
    """Per task and evolved agent: the median over runs of :func:`horizon_values`' ``first_50`` and ``fitness_window``
    and of the Table 2 value (``last``), with the runs counted."""
    evolved = online_df[online_df["agent"].astype(str).isin(EVOLVED_AGENTS)]
    if evolved.empty:
        return pd.DataFrame()
    h = horizon_values(evolved)
    v = run_values(evolved).astype({"task": str, "agent": str})
    keys = [c for c in ("task", "agent", *RUN_COLUMNS) if c in h.columns and c in v.columns]
    both = h.merge(v, on=keys)
    rank = {t: i for i, t in enumerate(paper.TASKS)}
    arank = {a: i for i, a in enumerate(EVOLVED_AGENTS)}
    rows = []
    for (task, agent), g in sorted(both.groupby(["task", "agent"]), key=lambda kv: (rank.get(kv[0][0], 99), kv[0][0],
                                                                                   arank.get(kv[0][1], 99))):
        rows.append({"task": paper.task_label(task), "agent": paper.agent_label(agent), "runs": len(g),
                     "first 50": format_number(g["first_50"].median()),
                     "fitness window": format_number(g["fitness_window"].median()),
                     "last": format_number(g["value"].median())})
    return pd.DataFrame(rows)


def table2_csv(long: pd.DataFrame, online_df: pd.DataFrame, budgets: Mapping[str, Mapping]) -> pd.DataFrame:
    """Table 2 as ``table2.csv`` (:data:`TABLE2_CSV_COLUMNS`): one row per (task, agent) of :func:`table2_long`;
    ``reading`` as :func:`_readings` gives it; ``seeds`` the runs pooled in the cell."""
    reading_of = _readings(online_df)
    horizons = horizon_values(online_df)
    records = []
    for r in long.itertuples(index=False):
        task, agent = str(r.task), str(r.agent)
        reading = reading_of(task, agent)
        b = budgets.get(task, {})
        h = horizons[(horizons["task"] == task) & (horizons["agent"] == agent)]
        records.append({"task": task, "agent": agent, "reading": reading,
                        "budget": b.get("evolved" if agent in EVOLVED_AGENTS else "other", ""),
                        "seeds": int(r.runs), "median": r.median, "min": r.min, "max": r.max, "paper": r.paper,
                        "fitness_window": float(h["fitness_window"].median()) if len(h) else float("nan"),
                        "first_50": float(h["first_50"].median()) if len(h) else float("nan")})
    return pd.DataFrame(records, columns=list(TABLE2_CSV_COLUMNS))


def part_costs(run_dirs_or_glob) -> pd.DataFrame:
    """Each part's wall time from the ``parts.csv`` logs under the given folders (:func:`plasticrl.runtime.io.log_part`):
    one row per (task, part) with ``runs`` (runs of the command that ran it) and ``wall_s`` (their sum); empty
    where no run logged its parts. A log that is not one is a :class:`ConfigError` naming the file."""
    frames = [read_parts_log(path) for root in _expand(run_dirs_or_glob) if root.is_dir()
              for path in sorted(root.rglob(PARTS_LOG))]
    if not frames:
        return pd.DataFrame(columns=["task", "part", "runs", "wall_s"])
    ran = pd.concat(frames, ignore_index=True).query("status == 'ran'")
    return (ran.groupby(["task", "part"], sort=False)["wall_s"].agg(runs="size", wall_s="sum").reset_index()
            .astype({"runs": int}).round({"wall_s": 1}))


def run_machines(run_dirs_or_glob) -> pd.DataFrame:
    """What the runs under the given folders ran on, from their ``provenance.jsonl`` logs
    (:func:`plasticrl.runtime.provenance.invocation`): one row per distinct combination of the fields that decide the
    numbers (:data:`~plasticrl.runtime.provenance.NUMERIC_FIELDS`, with the CPU's features), with ``invocations`` (lines)
    and ``folders``; empty where no run logged one."""
    rows = []
    for root in _expand(run_dirs_or_glob):
        if root.is_dir():
            for path in sorted(root.rglob(PROVENANCE_LOG)):
                rows += [{**line, "folder": str(path.parent)} for line in read_provenance(path)]
    keys = [*NUMERIC_FIELDS, "cpu_features"]
    if not rows:
        return pd.DataFrame(columns=[*keys, "invocations", "folders"])
    df = pd.DataFrame(rows).reindex(columns=[*keys, "folder"]).fillna("unknown").astype(str)
    return (df.groupby(keys, sort=False)["folder"].agg(invocations="size", folders="nunique").reset_index()
            .astype({"invocations": int, "folders": int}))


def redraw(
    run_dirs_or_glob,
    out_dir,
    *,
    p_schedule=None,
    gen_schedule=None,
    meta: Mapping | None = None,
    samples: str = "episodes",
) -> Path:
    """Rebuild the report from parquet files on disk (no simulation); return the report's path.

    Finds ``online.parquet``, ``evolution.parquet``, ``table1.parquet`` and
    ``generalisation.parquet`` under ``run_dirs_or_glob`` (a directory, a glob
    pattern, or a list of them), concatenates each kind and calls
    :func:`write_report`. The files used are listed in the report's metadata.
    """
    inputs = find_inputs(run_dirs_or_glob)
    if not inputs["online"]:
        raise ConfigError("redraw", f"no online.parquet found under {run_dirs_or_glob!r}")
    tables = {role: read_tables(paths) for role, paths in inputs.items()}
    meta = {**dict(meta or {}),
            "sources": {role: ", ".join(map(str, paths)) for role, paths in inputs.items() if paths}}
    costs = part_costs(run_dirs_or_glob)
    report = write_report(
        out_dir, tables["online"], tables["evolution"], tables["table1"], tables["generalisation"],
        p_schedule, gen_schedule, meta, samples=samples, costs=costs, machines=run_machines(run_dirs_or_glob),
    )
    if not costs.empty:
        write_csv(costs, Path(out_dir) / "cost.csv", index=False)
    long = pd.read_parquet(Path(out_dir) / "table2_runs.parquet")
    if not long.empty:
        roots = _expand(run_dirs_or_glob)
        budgets = task_budgets(inputs["online"], tables["evolution"], roots[0] if len(roots) == 1 else Path("/"))
        write_csv(table2_csv(long, tables["online"], budgets), Path(out_dir) / "table2.csv", index=False)
        write_csv(table2_seeds(tables["online"]), Path(out_dir) / "table2_seeds.csv", index=False)
    return report
