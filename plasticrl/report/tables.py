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

from ..errors import ConfigError

from .. import paper
from ..stats import (
    LABEL_COLUMNS,
    LABEL_ORDER,
    ONLINE_COLUMNS,
    _labels,
    _trial_means,
    categorise,
    last_episode_rows,
    mann_whitney,
    ordered,
    per_trial_means,
    require_columns,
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
