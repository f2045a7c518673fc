"""Figures 1, 2A and 2B of the paper as PNGs (matplotlib, Agg canvas).

Figures are drawn on a :class:`matplotlib.figure.Figure` with an explicit Agg
canvas (no pyplot state, no global backend switch) and saved without
``bbox_inches="tight"``, so their pixel size is fixed:

* Figure 1: ``FIGURE1_WIDTH_IN x FIGURE1_ROW_HEIGHT_IN`` inches per task row
  (see :func:`figure1_size_px`);
* Figures 2A and 2B: ``FIGURE2_SIZE_IN`` inches (:data:`FIGURE2_SIZE_PX`);

all at :data:`DPI` dots per inch.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from plasticrl.errors import ConfigError

from plasticrl.analysis import paper
from plasticrl.analysis.stats import ONLINE_COLUMNS
from plasticrl.report.tables import generation_labels, ordered, require_columns

DPI = 100
FIGURE1_WIDTH_IN = 10.0
FIGURE1_ROW_HEIGHT_IN = 2.5
FIGURE2_SIZE_IN = (10.0, 4.0)
FIGURE2_SIZE_PX = (int(FIGURE2_SIZE_IN[0] * DPI), int(FIGURE2_SIZE_IN[1] * DPI))

EVOLUTION_COLUMNS = ("task", "trial", "generation", "best")

#: Line styles of the online curves, as in the caption of the paper's Figure 1.
AGENT_STYLES: dict[str, dict] = {
    "rule_final": {"color": "black", "linestyle": "-", "linewidth": 1.2},
    "rule_gen0": {"color": "0.55", "linestyle": "-", "linewidth": 1.2},
    "sarsa_full": {"color": "black", "linestyle": ":", "linewidth": 1.4},
    "sarsa_partial": {"color": "0.55", "linestyle": ":", "linewidth": 1.4},
    "rule_paper": {"color": "tab:red", "linestyle": "--", "linewidth": 1.0},
    "sarsa_full_replacing": {"color": "tab:blue", "linestyle": ":", "linewidth": 1.0},
}
AGENT_ORDER = ("rule_final", "rule_gen0", "sarsa_full", "sarsa_partial", "rule_paper", "sarsa_full_replacing")


def figure1_size_px(n_rows: int) -> tuple[int, int]:
    """(width, height) in pixels of a Figure 1 PNG with ``n_rows`` task rows."""
    return int(round(FIGURE1_WIDTH_IN * DPI)), int(round(FIGURE1_ROW_HEIGHT_IN * n_rows * DPI))


# --------------------------------------------------------------------------- helpers


def new_figure(size_in) -> Figure:
    fig = Figure(figsize=size_in, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path) -> Path:
    """``fig`` as a PNG at ``path``, atomically (:func:`plasticrl.runtime.io.atomic_write`)."""
    from plasticrl.runtime.io import atomic_write

    return atomic_write(Path(path), lambda tmp: fig.savefig(tmp, dpi=DPI, format="png"))


def _no_data(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4")
    ax.set_xticks([])
    ax.set_yticks([])


def _tasks(df: pd.DataFrame | None) -> list[str]:
    return [] if df is None or df.empty else list(df["task"].astype(str).unique())


def _mean_curves(online_df: pd.DataFrame, max_episodes: int | None) -> dict[str, pd.Series]:
    """agent -> mean return per episode over trials (episodes < ``max_episodes``)."""
    df = online_df
    if max_episodes is not None:
        df = df[df["episode"] < max_episodes]
    agents = df["agent"].astype(str)
    curves = df.groupby([agents, "episode"])["return"].mean()
    return {a: curves.loc[a] for a in ordered(agents.unique(), AGENT_ORDER)}


def _plot_online(ax, online_df: pd.DataFrame, max_episodes: int | None = None, labels: dict | None = None) -> None:
    """Mean return per episode over trials, one line per agent in the Figure 1 styles; ``labels``: agent -> legend
    text (default the paper's label)."""
    if online_df.empty:
        _no_data(ax, "no online data")
        return
    for agent, curve in _mean_curves(online_df, max_episodes).items():
        style = AGENT_STYLES.get(agent, {"linewidth": 1.0})
        ax.plot(curve.index.to_numpy(), curve.to_numpy(), label=(labels or {}).get(agent, paper.agent_label(agent)), **style)
    ax.set_xlabel("episode")
    ax.set_ylabel("mean return")


def _plot_evolution(ax, evolution_df: pd.DataFrame) -> None:
    """Best fitness per generation: mean over evolutionary trials, std as error bars."""
    if evolution_df.empty:
        _no_data(ax, "no evolution data")
        return
    stats = evolution_df.groupby("generation")["best"].agg(["mean", "std"])
    ax.errorbar(
        stats.index.to_numpy(), stats["mean"].to_numpy(), yerr=stats["std"].fillna(0.0).to_numpy(),
        color="black", ecolor="0.6", elinewidth=0.8, capsize=1.5, linewidth=1.2,
    )
    _mark_target(ax, evolution_df)
    ax.set_xlabel("generation")
    ax.set_ylabel("best fitness")


def _mark_target(ax, evolution_df: pd.DataFrame) -> None:
    """Say how many evolutionary trials stopped at ``evolution.target`` (their curves run on flat after it) and,
    when all did, mark the generation by which they had (the paper's "at generation 86 ... in all trials")."""
    if "at_target" not in evolution_df or not evolution_df["at_target"].any():
        return
    keys = [c for c in ("seed", "run", "trial") if c in evolution_df]
    n = evolution_df.groupby(keys, observed=True).ngroups
    first = evolution_df[evolution_df["at_target"].astype(bool)].groupby(keys, observed=True)["generation"].min()
    text = f"{len(first)}/{n} trials at the target (flat after it)"
    if len(first) == n:
        ax.axvline(int(first.max()), color="0.5", linestyle=":", linewidth=0.8)
        text += f"; all by generation {int(first.max())}"
    ax.text(0.98, 0.04, text, transform=ax.transAxes, ha="right", va="bottom", fontsize=7, color="0.3")


def _schedule_array(p_per_episode) -> np.ndarray | None:
    if p_per_episode is None:
        return None
    p = np.asarray(p_per_episode, dtype=float)
    if p.ndim != 1:
        raise ConfigError("p_per_episode", f"must be one-dimensional, got shape {p.shape}")
    return p


def _shade_schedule(ax, p: np.ndarray | None, n_episodes: int, fontsize: float) -> None:
    """Background band per run of equal difficulty, darker for harder, labelled E / E-M / M / M-H / H."""
    if p is None or p.size == 0:
        return
    p = p[:n_episodes]
    starts = np.concatenate([[0], np.flatnonzero(np.diff(p) != 0) + 1])
    ends = np.concatenate([starts[1:], [p.size]])
    label_transform = ax.get_xaxis_transform()  # x in data, y in axes units
    for start, end in zip(starts, ends):
        level = float(p[start])
        shade = 0.97 - 0.17 * float(np.clip(level, 0.0, 1.0))
        ax.axvspan(start - 0.5, end - 0.5, color=str(shade), zorder=0, linewidth=0)
        ax.text((start + end - 1) / 2, 0.98, paper.level_label(level), transform=label_transform,
                ha="center", va="top", fontsize=fontsize, color="0.3")


def _task_rows(online_df: pd.DataFrame | None, task: str | None, key: str) -> pd.DataFrame:
    require_columns(online_df, ONLINE_COLUMNS, key)
    if task is None:
        tasks = _tasks(online_df)
        if len(tasks) > 1:
            raise ConfigError(key, f"holds several tasks {tasks}; pass task=")
        return online_df
    return online_df[online_df["task"].astype(str) == task]


def _ns_figure(online_df, p_per_episode, path, max_episodes, title, label_fontsize) -> Path:
    p = _schedule_array(p_per_episode)
    fig = new_figure(FIGURE2_SIZE_IN)
    ax = fig.add_subplot()
    shown = online_df if max_episodes is None else online_df[online_df["episode"] < max_episodes]
    n = int(shown["episode"].max()) + 1 if not shown.empty else (p.size if p is not None else 0)
    _plot_online(ax, shown)
    if p is not None and p.size:
        _shade_schedule(ax, p, n, label_fontsize)
        low, high = ax.get_ylim()
        ax.set_ylim(low, high + 0.08 * (high - low))  # headroom for the level labels
    if not shown.empty:
        ax.set_xlim(-0.5, n - 0.5)
        ax.legend(loc="lower right", fontsize=8, framealpha=0.9)
    ax.set_title(title, fontsize=10)
    return save_figure(fig, path)


# --------------------------------------------------------------------------- figures


def figure1(evolution_df: pd.DataFrame | None, online_df: pd.DataFrame | None, path) -> Path:
    """Figure 1: one row per task present; left evolution, right online performance.

    Left: best fitness per generation, mean over evolutionary trials, standard
    deviation as error bars. Right: mean return per episode over test trials for
    rule_final (black solid), rule_gen0 (grey solid), sarsa_full (black dotted),
    sarsa_partial (grey dotted), plus rule_paper (red dashed) if present; the NS
    mountain car shows its first 600 episodes. Returns ``path``.
    """
    if evolution_df is not None:
        require_columns(evolution_df, EVOLUTION_COLUMNS, "evolution")
    if online_df is not None:
        require_columns(online_df, ONLINE_COLUMNS, "online")
    tasks = ordered(_tasks(evolution_df) + _tasks(online_df), paper.TASKS)
    if not tasks:
        raise ConfigError("figure1", "no evolution or online rows to plot")

    fig = new_figure((FIGURE1_WIDTH_IN, FIGURE1_ROW_HEIGHT_IN * len(tasks)))
    axes = fig.subplots(len(tasks), 2, squeeze=False)
    empty = pd.DataFrame(columns=list(ONLINE_COLUMNS) + ["generation", "best"])
    labels = {} if online_df is None or online_df.empty else generation_labels(online_df, evolution_df)
    shown = None
    for row, task in enumerate(tasks):
        left, right = axes[row]
        evo = empty if evolution_df is None else evolution_df[evolution_df["task"].astype(str) == task]
        onl = empty if online_df is None else online_df[online_df["task"].astype(str) == task]
        _plot_evolution(left, evo)
        task_labels = {a: label for (t, a), label in labels.items() if t == task}
        _plot_online(right, onl, paper.FIGURE1_EPISODES.get(task), task_labels)
        left.set_title(f"{paper.task_label(task)}: evolution", fontsize=9)
        right.set_title(f"{paper.task_label(task)}: online", fontsize=9)
        if not onl.empty and task_labels != shown:  # a legend where the labels change (a task's own budget)
            right.legend(fontsize=7, loc="lower right", framealpha=0.9)
            shown = task_labels
    return save_figure(fig, path)


def figure2a(online_df: pd.DataFrame, p_per_episode, path, *, task: str | None = "ns_mountain_car") -> Path:
    """Figure 2A: NS mountain car, first 1500 episodes, all agents, schedule shaded.

    ``p_per_episode`` is the difficulty p of every episode (array or Series, as
    the engine defines the schedule; ``None`` draws no shading). Rows of other
    tasks are ignored (``task=None`` uses all rows). Returns ``path``.
    """
    rows = _task_rows(online_df, task, "online")
    return _ns_figure(rows, p_per_episode, path, paper.FIGURE2A_EPISODES,
                      "NS mountain car (first 1500 episodes)", label_fontsize=6)


def figure2b(online_df_generalisation: pd.DataFrame, p_per_episode, path, *, task: str | None = None) -> Path:
    """Figure 2B: the generalisation run (210 episodes, 10-episode blocks over five levels).

    Bands are shaded by difficulty and labelled E, E-M, M, M-H, H (p = 0, 0.25,
    0.5, 0.75, 1). All episodes of the table are drawn; if it holds several
    tasks, pick one with ``task``. Returns ``path``.
    """
    rows = _task_rows(online_df_generalisation, task, "generalisation")
    return _ns_figure(rows, p_per_episode, path, None,
                      "NS mountain car generalisation (gravity changes every 10 episodes)", label_fontsize=7)
