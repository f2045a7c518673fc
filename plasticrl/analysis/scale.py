"""One scale for every task: a return as a fraction of the way from the task's Gen 0 level to its best.

The paper's four tasks (Section 3.1) pay returns on incomparable scales (-1000 .. -74 for the acrobot,
up to 100,000 for cart pole), so a rule tested on several tasks (the transfer matrix) or trained on
several at once (a multi-task rule, the direction Sections 1 and 5 point to) needs one scale::

    normalised = (R - floor) / (ceiling - floor)

* ``floor``: the task's **Gen 0 level**, Table 2's "Rule (Gen 0)" column (Section 4): mountain car
  -158.0, acrobot -179.9, cart pole 457.4, NS mountain car -730.2. 0 means "no better than the best
  random rule of the paper's generation 0"; negative values are worse than that.
* ``ceiling``: the task's **best known level**: mountain car -101, Table 1's optimum for the standard
  task (gravity 0.0025, the "medium" level); cart pole the success cap, 100,000 steps, or the step cap
  in force when a run caps episodes shorter (``min(100000, max_steps)``; a balancing rule scores 1);
  acrobot -67.8 and NS mountain car -219.8, the best entry of their Table 2 row (SARSA (full) and
  Rule (Gen 100)). 1 means "as good as the best the paper reports".

``R`` is any return on the task's own scale: a Section 3.5 fitness or a Table 2 measure (the mean over
trials of each trial's mean return over its last N episodes). The map is affine, so the normalised
mean is the mean of the normalised trials. Defined here once; the agents (``agents/transfer.py``,
``agents/general.py``) and the report (``report/general.py``) import it.
"""

from __future__ import annotations

import numpy as np

from plasticrl.errors import ConfigError
from plasticrl.analysis.paper import TABLE1, TABLE2, TASKS

#: The tasks with a normalisation: those of Table 2, in the paper's order.
NORMALISED_TASKS: tuple[str, ...] = TASKS

#: Cart pole's success level (Section 3.1): the paper's 100k.
CART_POLE_CAP = 100_000

#: 0 on the normalised scale: Table 2's Rule (Gen 0) column.
FLOOR: dict[str, float] = {task: TABLE2[task]["rule_gen0"] for task in TASKS}

#: 1 on the normalised scale (cart pole: before any step cap, see :func:`ceiling`).
CEILING: dict[str, float] = {
    "mountain_car": TABLE1[("mountain_car", "medium")],  # -101: Table 1's optimum at the standard gravity
    "acrobot": max(TABLE2["acrobot"].values()),  # -67.8: SARSA (full)
    "cart_pole": float(CART_POLE_CAP),  # 100k: balanced for the whole episode
    "ns_mountain_car": max(TABLE2["ns_mountain_car"].values()),  # -219.8: Rule (Gen 100)
}

#: Where each level comes from, for the docs and the report.
SOURCES: dict[str, str] = {
    "mountain_car": "floor: Table 2 Rule (Gen 0); ceiling: Table 1 optimum, standard task (-101)",
    "acrobot": "floor: Table 2 Rule (Gen 0); ceiling: Table 2 best (SARSA full, -67.8)",
    "cart_pole": "floor: Table 2 Rule (Gen 0); ceiling: the step cap (100k, or max_steps when shorter)",
    "ns_mountain_car": "floor: Table 2 Rule (Gen 0); ceiling: Table 2 best (Rule Gen 100, -219.8)",
}


def check_task(task: str, key: str = "task") -> str:
    """``task`` if it has a normalisation, else a :class:`ConfigError` for ``key``."""
    if str(task) not in FLOOR:
        raise ConfigError(key, f"task {task!r} has no normalisation (Table 2 covers {', '.join(NORMALISED_TASKS)})")
    return str(task)


def ceiling(task: str, max_steps: int | None = None) -> float:
    """1 on ``task``'s scale; cart pole's is ``min(100000, max_steps)`` (the longest episode allowed)."""
    check_task(task)
    if task == "cart_pole" and max_steps is not None:
        return float(min(CART_POLE_CAP, int(max_steps)))
    return float(CEILING[task])


def bounds(task: str, max_steps: int | None = None, key: str = "task") -> tuple[float, float]:
    """``(floor, ceiling)`` of ``task`` (``max_steps``: the episode cap in force); a cap at or below
    cart pole's floor leaves no scale and is a :class:`ConfigError` for ``key``."""
    check_task(task, key)
    lo, hi = FLOOR[task], ceiling(task, max_steps)
    if not hi > lo:
        raise ConfigError(key, f"{task}'s step cap {max_steps} leaves no scale: it must exceed the floor {lo:g} (Table 2, Gen 0)")
    return lo, hi


def normalise(task: str, value, max_steps: int | None = None):
    """``(value - floor) / (ceiling - floor)`` for ``task``; arrays are normalised elementwise."""
    lo, hi = bounds(task, max_steps)
    out = (np.asarray(value, dtype=np.float64) - lo) / (hi - lo)
    return float(out) if out.ndim == 0 else out


def denormalise(task: str, value, max_steps: int | None = None):
    """The return on ``task``'s own scale of a normalised ``value`` (the inverse of :func:`normalise`)."""
    lo, hi = bounds(task, max_steps)
    out = lo + np.asarray(value, dtype=np.float64) * (hi - lo)
    return float(out) if out.ndim == 0 else out
