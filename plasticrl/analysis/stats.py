"""Statistics of the online tables, shared by the agents (summary lines) and the report.

Table 2 measures "the average return per episode per trial over the last N episodes" (N = 200, or
500 for the NS mountain car; :mod:`plasticrl.analysis.paper`): for every run and trial we average the returns of
the trial's last N episodes (:func:`per_trial_means`) and then average those per-trial means over trials.

Runs. Every grouping is by run as well as by agent, task and trial: tables carry a ``seed`` and a
``run`` column (:data:`RUN_COLUMNS`, where present), so frames of several runs read together never pool
trial ``k`` of one seed with trial ``k`` of another.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats

from plasticrl.analysis import paper
from plasticrl.errors import ConfigError

#: Columns that hold labels; stored as pandas categoricals.
LABEL_COLUMNS: tuple[str, ...] = ("agent", "task", "domain", "level", "run")

ONLINE_COLUMNS: tuple[str, ...] = ("agent", "task", "trial", "episode", "return")

#: Columns that tell runs apart; each statistic groups by those present.
RUN_COLUMNS: tuple[str, ...] = ("seed", "run")


def require_columns(df: pd.DataFrame, columns: Sequence[str], key: str) -> None:
    """Raise :class:`ConfigError` for ``key`` unless ``df`` has every column."""
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ConfigError(key, f"missing column(s) {missing}; has {list(df.columns)}")


def ordered(values, preferred: Sequence[str]) -> list[str]:
    """Distinct ``values`` as strings: those in ``preferred`` first (in that order), then the rest sorted."""
    present = {str(v) for v in values}
    return [v for v in dict.fromkeys(preferred) if v in present] + sorted(present.difference(preferred))


#: Preferred category order of each label column (the paper's order).
LABEL_ORDER: dict[str, tuple[str, ...]] = {
    "agent": paper.AGENTS + paper.EXTRA_AGENTS,
    "task": paper.TASKS + paper.TABLE1_DOMAINS,
    "domain": paper.TABLE1_DOMAINS,
    "level": paper.LEVELS,
}


def categorise(df: pd.DataFrame) -> pd.DataFrame:
    """Copy of ``df`` with every label column (:data:`LABEL_COLUMNS`) as a categorical in the paper's order.

    Categories are the values present, those known to the paper first (so
    sorting and grouping follow the paper's tables), then the rest alphabetically.
    """
    out = df.copy()
    for col in LABEL_COLUMNS:
        if col in out.columns:
            values = out[col].astype(str)
            out[col] = pd.Categorical(values, categories=ordered(values.unique(), LABEL_ORDER.get(col, ())))
    return out


def _labels(df: pd.DataFrame, column: str) -> pd.Series:
    return df[column].astype(str)


def _window_sizes(tasks: pd.Series, last: int | None) -> pd.Series:
    if last is None:
        return tasks.astype(str).map(paper.last_episodes).astype(int)
    if isinstance(last, bool) or not isinstance(last, (int, np.integer)) or last < 1:
        raise ConfigError("last", f"must be an integer >= 1 or None, got {last!r}")
    return pd.Series(int(last), index=tasks.index)



def last_episode_rows(online_df: pd.DataFrame, last: int | None = None) -> pd.DataFrame:
    """Rows of the last N episodes of every (agent, task, run, trial).

    N is ``last`` if given, else the task's Table 2 window (:func:`paper.last_episodes`).
    "Last" means the N largest episode numbers of the trial; a trial with fewer
    than N episodes contributes all of them.
    """
    require_columns(online_df, ONLINE_COLUMNS, "online")
    df = online_df.reset_index(drop=True)
    df = df.assign(agent=_labels(df, "agent"), task=_labels(df, "task"))
    keys = trial_keys(df)
    df = df.sort_values(keys + ["episode"], kind="stable")
    from_end = df.groupby(keys, sort=False, observed=True).cumcount(ascending=False)
    return df[from_end < _window_sizes(df["task"], last)].reset_index(drop=True)


def per_trial_means(online_df: pd.DataFrame, last: int | None = None) -> pd.DataFrame:
    """Mean return per episode of each trial over its last N episodes.

    Returns one row per (agent, task, run, trial) with columns ``agent``, ``task``, the run
    columns present (``seed``, ``run``), ``trial``, ``mean_return`` and ``episodes`` (how many episodes were averaged).
    N comes from the task's window (200; 500 for ``ns_mountain_car``) unless ``last`` is given.
    """
    return _trial_means(last_episode_rows(online_df, last))


def trial_keys(df: pd.DataFrame) -> list[str]:
    """The columns that name one RL trial: agent, task, the run columns present, trial."""
    return ["agent", "task", *(c for c in RUN_COLUMNS if c in df.columns), "trial"]


def _trial_means(rows: pd.DataFrame) -> pd.DataFrame:
    out = (
        rows.groupby(trial_keys(rows), sort=True, observed=True)["return"]
        .agg(mean_return="mean", episodes="size")
        .reset_index()
    )
    return categorise(out)


def mann_whitney(x, y) -> tuple[float, float]:
    """Two-sided Mann–Whitney U of ``x`` against ``y``: ``(U_x, p)``; NaNs if either is empty."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size == 0 or y.size == 0:
        return math.nan, math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = stats.mannwhitneyu(x, y, alternative="two-sided")
    return float(res.statistic), float(res.pvalue)




def run_values(online_df: pd.DataFrame, last: int | None = None) -> pd.DataFrame:
    """One row per (agent, task, run): that run's Table 2 value, the mean over its trials of :func:`per_trial_means`.

    Columns: ``agent``, ``task``, the run columns present, ``value``, ``trials``. A run is one draw of
    the whole protocol (one seed: training and testing), so the spread of ``value`` over runs is the
    spread a reader of a single-run table cannot see.
    """
    means = per_trial_means(online_df, last)
    keys = ["agent", "task", *(c for c in RUN_COLUMNS if c in means.columns)]
    out = means.groupby(keys, sort=True, observed=True)["mean_return"].agg(value="mean", trials="size").reset_index()
    return categorise(out)


def rank_biserial(u: float, n_x: int, n_y: int) -> float:
    """The Mann–Whitney effect size ``r = 2 U_x / (n_x n_y) - 1`` in [-1, 1]: P(x > y) - P(x < y).

    With returns, ``r > 0`` means the first sample tends to score higher (better); 0 no tendency.
    """
    if n_x == 0 or n_y == 0 or math.isnan(u):
        return math.nan
    return 2.0 * u / (n_x * n_y) - 1.0


def spread(values) -> tuple[float, float, float]:
    """``(median, min, max)`` of ``values`` (NaNs if empty)."""
    v = np.asarray(values, dtype=float)
    v = v[~np.isnan(v)]
    if v.size == 0:
        return math.nan, math.nan, math.nan
    return float(np.median(v)), float(v.min()), float(v.max())
