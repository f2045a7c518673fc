"""Tables 1 and 2 from the engine's parquet tables, and a small Markdown formatter.

Table 2 measures "the average return per episode per trial over the last N
episodes" (N = 200, or 500 for the NS mountain car; see :mod:`.paper`):
for every (agent, task, trial) we average the returns of the trial's last N
episodes (:func:`per_trial_means`) and then average those per-trial means over
trials.

Mann–Whitney samples
--------------------
The paper says the U-test was performed "on these last episodes". We read that
literally: by default (``samples="episodes"``) each sample is the **per-episode
returns of the last N episodes, pooled over all trials** of an agent (e.g.
30 trials x 200 episodes = 6000 values). This is the only reading under which
the paper's "p < 0.001 in all tasks" is attainable for the cart pole, where the
evolved rule scores 100k in every trial and SARSA (full) in 27 of 30: thirty
per-trial means per side cannot separate those at p < 0.001, six thousand
episode returns can. Pooled episodes are not independent (successive episodes
of one trial are correlated), so the p-values are optimistic; the alternative,
``samples="trials"``, tests the per-trial means (one value per trial), which
are independent.

``U`` is the statistic of the first sample (``rule_final``) as returned by
``scipy.stats.mannwhitneyu(x, y, alternative="two-sided")``: the number of
(x, y) pairs with x > y plus half the ties; ``U_x + U_y = n_x * n_y``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from plasticrl.errors import ConfigError

from plasticrl.analysis import paper
from plasticrl.report.common import gap
from plasticrl.analysis.stats import (
    _labels,
    _trial_means,
    categorise,
    last_episode_rows,
    mann_whitney,
    ordered,
    rank_biserial,
    require_columns,
    run_values,
    spread,
)

TABLE1_COLUMNS: tuple[str, ...] = ("domain", "level", "sarsa_best")

#: Allowed values of the ``samples`` argument of :func:`table2`.
SAMPLE_KINDS: tuple[str, ...] = ("episodes", "trials")

#: SARSA variants the evolved rule is tested against, in column order.
SARSA_AGENTS: tuple[str, ...] = ("sarsa_full", "sarsa_partial")


def _by_agent_task(frame: pd.DataFrame, column: str) -> dict[tuple[str, str], np.ndarray]:
    """(agent, task) -> values of ``column``."""
    return {
        (str(agent), str(task)): group[column].to_numpy(dtype=float)
        for (agent, task), group in frame.groupby(["agent", "task"], observed=True)
    }


def table2(
    online_df: pd.DataFrame,
    *,
    samples: str = "episodes",
    last: int | None = None,
    tasks: Sequence[str] | None = None,
) -> pd.DataFrame:
    """Our Table 2 beside the paper's, with Mann–Whitney U-tests.

    One row per task: the paper's four tasks plus any other task in ``online_df``
    (or exactly ``tasks`` if given). Columns:

    * ``task``, ``window`` (N, the number of last episodes averaged);
    * for each agent of :data:`paper.AGENTS` (and ``rule_paper`` if present):
      ``<agent>`` — ours, the mean over trials of :func:`per_trial_means` — and
      ``<agent>_paper``, the paper's value (``rule_paper`` is set beside "Rule (Gen 100)");
    * for each SARSA variant ``s``: ``U_vs_<s>`` and ``p_vs_<s>``, the two-sided
      Mann–Whitney U of ``rule_final`` against ``s``.

    ``samples="episodes"`` (default) tests the per-episode returns of the last N
    episodes pooled over trials; ``samples="trials"`` tests the per-trial means.
    Missing agents or tasks give NaN cells.
    """
    if samples not in SAMPLE_KINDS:
        raise ConfigError("samples", f"must be one of {list(SAMPLE_KINDS)}, got {samples!r}")
    rows = last_episode_rows(online_df, last)
    means = _trial_means(rows)
    ours = {key: float(values.mean()) for key, values in _by_agent_task(means, "mean_return").items()}
    # the U-test samples (see the module docstring)
    tested = _by_agent_task(rows, "return") if samples == "episodes" else _by_agent_task(means, "mean_return")

    present_agents = {agent for agent, _ in ours}
    agents = list(paper.AGENTS) + [a for a in paper.EXTRA_AGENTS if a in present_agents]
    if tasks is None:
        tasks = ordered(list(paper.TASKS) + [task for _, task in ours], paper.TASKS)

    empty = np.array([])
    table = []
    for task in map(str, tasks):
        row: dict[str, object] = {"task": task, "window": int(last if last is not None else paper.last_episodes(task))}
        for agent in agents:
            row[agent] = ours.get((agent, task), math.nan)
            row[f"{agent}_paper"] = paper.table2_value(task, agent)
        for sarsa in SARSA_AGENTS:
            u, p = mann_whitney(tested.get(("rule_final", task), empty), tested.get((sarsa, task), empty))
            row[f"U_vs_{sarsa}"] = u
            row[f"p_vs_{sarsa}"] = p
        table.append(row)
    out = categorise(pd.DataFrame(table))
    out.attrs["samples"] = samples
    return out


def generations_reached(evolution_df: pd.DataFrame | None) -> dict[tuple[str, str], int]:
    """(task, run) -> the number of generations each evolutionary trial of the run ran (its largest)."""
    if evolution_df is None or evolution_df.empty or "run" not in evolution_df.columns:
        return {}
    g = evolution_df.assign(task=_labels(evolution_df, "task"), run=_labels(evolution_df, "run"))
    return {(t, r): int(v) + 1 for (t, r), v in g.groupby(["task", "run"], observed=True)["generation"].max().items()}


def _generation_label(agent: str, gens: list[int]) -> str:
    label = paper.agent_label(agent)
    if agent != "rule_final" or not gens:
        return label
    lo, hi = min(gens), max(gens)
    return f"Rule (Gen {lo})" if lo == hi else f"Rule (Gen {lo}-{hi})"


def generation_labels(online_df: pd.DataFrame, evolution_df: pd.DataFrame | None) -> dict[tuple[str, str], str]:
    """(task, agent) -> the agent's label, the evolved rule's naming the generations its runs actually reached
    ("Rule (Gen 30)" for the quick budget; the paper's "Rule (Gen 100)" only when 100 were run)."""
    gens = generations_reached(evolution_df)
    out = {}
    for (task, agent), g in online_df.groupby([_labels(online_df, "task"), _labels(online_df, "agent")], observed=True):
        run_gens = [gens.get((task, str(r))) for r in g["run"].astype(str).unique()] if "run" in g.columns else []
        out[(task, agent)] = _generation_label(agent, [] if None in run_gens else run_gens)
    return out


def table2_long(online_df: pd.DataFrame, evolution_df: pd.DataFrame | None = None, *, last: int | None = None) -> pd.DataFrame:
    """Table 2 over runs, one row per (task, agent): the median, min and max over runs (seeds) of each
    run's Table 2 value (:func:`plasticrl.analysis.stats.run_values`), beside the paper's.

    Columns: ``task``, ``agent``, ``label`` (the paper's label; the evolved rule's names the generations
    it actually reached, e.g. "Rule (Gen 30)" for a reduced budget), ``window``, ``runs``, ``median``,
    ``min``, ``max``, ``paper`` and ``gap`` (:func:`plasticrl.report.common.gap`: positive is above the paper).
    """
    values = run_values(online_df, last)
    labels = generation_labels(online_df, evolution_df)
    rows = []
    tasks = ordered(values["task"].astype(str).unique(), paper.TASKS)
    agents = ordered(values["agent"].astype(str).unique(), paper.AGENTS + paper.EXTRA_AGENTS)
    for task in tasks:
        for agent in agents:
            sel = values[(values["task"].astype(str) == task) & (values["agent"].astype(str) == agent)]
            if sel.empty:
                continue
            med, lo, hi = spread(sel["value"])
            ref = paper.table2_value(task, agent)
            rows.append({
                "task": task, "agent": agent, "label": labels.get((task, agent), paper.agent_label(agent)),
                "window": int(last if last is not None else paper.last_episodes(task)), "runs": int(len(sel)),
                "median": med, "min": lo, "max": hi, "paper": ref,
                "gap": gap(med, ref),
            })
    return categorise(pd.DataFrame(rows))


def rule_vs_sarsa(online_df: pd.DataFrame, *, last: int | None = None, bound: float = paper.PAPER_P_BOUND) -> pd.DataFrame:
    """The evolved rule against each SARSA variant, run by run; one row per (task, SARSA variant).

    Per run of ``rule_final``: the two-sided Mann–Whitney U of its per-trial means (one value per
    test trial: independent samples) against SARSA's, the primary test; and the same test on the
    per-episode returns of the last N episodes pooled over trials, the paper's reading of "on these
    last episodes" (correlated samples: optimistic p-values). Effect size: the rank-biserial ``r``
    (:func:`plasticrl.analysis.stats.rank_biserial`, > 0: ours better) of the per-trial means.

    Columns: ``task``, ``sarsa``, ``runs``, ``ours`` (median over runs), ``sarsa_value``, ``better`` /
    ``worse`` (runs with p < ``bound`` in that direction), ``effect`` / ``effect_min`` / ``effect_max``,
    ``p_runs`` / ``p_runs_max`` (median and largest per-run p), ``p_pooled`` (median pooled-episode p),
    ``p_floor`` (the smallest per-run p these sample sizes allow: fully separated samples) and
    ``direction``, a sentence.
    """
    rows_ep = last_episode_rows(online_df, last)
    means = _trial_means(rows_ep)
    out = []
    for task in ordered(means["task"].astype(str).unique(), paper.TASKS):
        m_task = means[means["task"].astype(str) == task]
        e_task = rows_ep[rows_ep["task"].astype(str) == task]
        rule = m_task[m_task["agent"].astype(str) == "rule_final"]
        if rule.empty:
            continue
        run_col = "run" if "run" in rule.columns else None
        run_ids = rule[run_col].astype(str).unique() if run_col else [None]
        for sarsa in SARSA_AGENTS:
            y = m_task.loc[m_task["agent"].astype(str) == sarsa, "mean_return"].to_numpy(float)
            y_ep = e_task.loc[e_task["agent"].astype(str) == sarsa, "return"].to_numpy(float)
            if y.size == 0:
                continue
            per = []
            for r in run_ids:
                sel = rule if r is None else rule[rule[run_col].astype(str) == r]
                x = sel["mean_return"].to_numpy(float)
                ep = e_task[e_task["agent"].astype(str) == "rule_final"]
                ep = ep if r is None else ep[ep[run_col].astype(str) == r]
                u, p = mann_whitney(x, y)
                _, p_ep = mann_whitney(ep["return"].to_numpy(float), y_ep)
                _, floor = mann_whitney(np.arange(x.size) + y.size, np.arange(y.size))  # fully separated samples
                per.append((float(x.mean()), rank_biserial(u, x.size, y.size), p, p_ep, floor))
            ours = [v[0] for v in per]
            eff = [v[1] for v in per]
            ps = [v[2] for v in per]
            better = sum(1 for e, p in zip(eff, ps) if p < bound and e > 0)
            worse = sum(1 for e, p in zip(eff, ps) if p < bound and e < 0)
            n = len(per)
            e_med, e_lo, e_hi = spread(eff)
            if n == 1:
                direction = "ours better" if better else "ours worse" if worse else "not significant"
            else:
                direction = f"ours better in {better}/{n} runs, worse in {worse}/{n}, not significant in {n - better - worse}/{n}"
            out.append({
                "task": task, "sarsa": sarsa, "runs": n, "ours": spread(ours)[0], "sarsa_value": float(y.mean()),
                "better": better, "worse": worse, "effect": e_med, "effect_min": e_lo, "effect_max": e_hi,
                "p_runs": spread(ps)[0], "p_runs_max": spread(ps)[2], "p_pooled": spread([v[3] for v in per])[0],
                "p_floor": max(v[4] for v in per),
                "direction": direction,
            })
    return categorise(pd.DataFrame(out))


# --------------------------------------------------------------------------- Table 1


def table1_view(table1_df: pd.DataFrame) -> pd.DataFrame:
    """Our Table 1 (best SARSA return per domain and level) beside the paper's and the exact optimum.

    Rows: the paper's six (domain, level) cells plus any others present. If
    several rows share a (domain, level) (concatenated runs), the best
    ``sarsa_best`` is kept, as the paper takes "the maximum return achieved from
    all episodes and all trials"; ``exact_optimum`` likewise takes the largest
    value given. Columns: ``domain``, ``level``, ``p``, ``sarsa_best``,
    ``paper``, ``exact_optimum``.
    """
    require_columns(table1_df, TABLE1_COLUMNS, "table1")
    df = table1_df.assign(domain=_labels(table1_df, "domain"), level=_labels(table1_df, "level"))
    for col in ("p", "exact_optimum"):
        if col not in df.columns:
            df[col] = math.nan
    best = df.groupby(["domain", "level"])[["sarsa_best", "exact_optimum", "p"]].max()

    domains = ordered(list(paper.TABLE1_DOMAINS) + list(best.index.get_level_values(0)), paper.TABLE1_DOMAINS)
    rows = []
    for domain in domains:
        levels = ordered(
            list(paper.LEVELS) + [lv for (d, lv) in best.index if d == domain], paper.LEVELS
        )
        for level in levels:
            have = (domain, level) in best.index
            p = best.at[(domain, level), "p"] if have else math.nan
            rows.append(
                {
                    "domain": domain,
                    "level": level,
                    "p": float(paper.LEVEL_P.get(level, math.nan) if pd.isna(p) else p),
                    "sarsa_best": float(best.at[(domain, level), "sarsa_best"]) if have else math.nan,
                    "paper": paper.table1_value(domain, level),
                    "exact_optimum": float(best.at[(domain, level), "exact_optimum"]) if have else math.nan,
                }
            )
    return categorise(pd.DataFrame(rows))


# --------------------------------------------------------------------------- Markdown


def format_number(x, *, compact: bool = False, decimals: int = 1) -> str:
    """Format a number for a table: ``decimals`` decimals, "" for NaN.

    With ``compact``, values of magnitude >= 10 000 are written in thousands as
    the paper does (100000 -> "100k", 99800 -> "99.8k").
    """
    if x is None or (isinstance(x, (float, np.floating)) and math.isnan(x)):
        return ""
    if isinstance(x, (bool, np.bool_)):
        return str(bool(x))
    integer = isinstance(x, (int, np.integer))
    x = float(x)
    if compact and abs(x) >= 10_000:
        text = f"{x / 1000:.{decimals}f}"
        if "." in text:
            text = text.rstrip("0").rstrip(".")
        return f"{text}k"
    return f"{x:.0f}" if integer else f"{x:.{decimals}f}"


def format_spread(median, low, high, n: int) -> str:
    """``median [min, max]`` of ``n`` values ("" for none, the median alone for one), compact numbers."""
    if n == 0 or math.isnan(median):
        return ""
    text = format_number(median, compact=True)
    return text if n == 1 else f"{text} [{format_number(low, compact=True)}, {format_number(high, compact=True)}]"


def format_p(p) -> str:
    """Format a p-value: three significant digits, "" for NaN, "<1e-300" for underflow."""
    if p is None or math.isnan(float(p)):
        return ""
    p = float(p)
    if p < 1e-300:
        return "<1e-300"
    return f"{p:.3g}"


def format_u(u) -> str:
    """Format a U statistic: an integer, or with one decimal for a half (ties)."""
    if u is None or math.isnan(float(u)):
        return ""
    u = float(u)
    return f"{u:.0f}" if u.is_integer() else f"{u:.1f}"


def _cell_formatter(column: str, compact: bool):
    name = str(column)
    if name.startswith("p_"):
        return format_p
    if name.startswith("U_"):
        return format_u
    return lambda v: format_number(v, compact=compact)


def _cell(value, fmt) -> str:
    if isinstance(value, str):
        text = value
    elif isinstance(value, (int, float, np.integer, np.floating, bool, np.bool_)) or value is None:
        text = fmt(value)
    elif pd.isna(value):
        text = ""
    else:
        text = str(value)
    return text.replace("|", "\\|").replace("\n", " ")


def to_markdown(
    df: pd.DataFrame,
    *,
    compact: bool = False,
    index: bool = False,
    formats: Mapping[str, object] | None = None,
) -> str:
    """A GitHub-flavoured Markdown table of ``df`` (no ``tabulate`` needed).

    Numbers get one decimal (``compact`` writes >= 10 000 as "100k"); columns
    named ``p_*`` are formatted as p-values and ``U_*`` as U statistics;
    ``formats`` maps column names to custom ``value -> str`` callables.
    Numeric columns are right-aligned.
    """
    frame = df.reset_index() if index else df
    formats = dict(formats or {})
    headers = [str(c) for c in frame.columns]
    columns = [
        [_cell(v, formats.get(str(c)) or _cell_formatter(c, compact)) for v in frame[c].tolist()]
        for c in frame.columns
    ]
    body = [list(r) for r in zip(*columns)]
    numeric = [pd.api.types.is_numeric_dtype(frame[c]) and not pd.api.types.is_bool_dtype(frame[c]) for c in frame.columns]
    widths = [max([len(h), 3] + [len(r[i]) for r in body]) for i, h in enumerate(headers)]

    def line(cells):
        padded = [c.rjust(w) if num else c.ljust(w) for c, w, num in zip(cells, widths, numeric)]
        return "| " + " | ".join(padded) + " |"

    rule = "|" + "|".join(("-" * (w + 1) + ":") if num else ("-" * (w + 2)) for w, num in zip(widths, numeric)) + "|"
    return "\n".join([line(headers), rule] + [line(r) for r in body]) + "\n"
