"""The paper's published numbers, as data.

Source: "Toward Nonlinear Local RL Rules through Neuroevolution", Section 4,
Table 1 (target performance of the mountain car variants), Table 2
(average return per episode per trial over the last episodes) and Table 4 (the evolved rules).

Nothing here is computed; the agents and the report compare our numbers against these.
"""

from __future__ import annotations

import math

#: Tasks of Table 2 / Figure 1, in the paper's row order.
TASKS: tuple[str, ...] = ("mountain_car", "acrobot", "cart_pole", "ns_mountain_car")

#: Human-readable task names (paper spelling); unknown tasks fall back to their id.
TASK_LABELS: dict[str, str] = {
    "mountain_car": "Mountain Car",
    "acrobot": "Acrobot",
    "cart_pole": "Cart Pole",
    "ns_mountain_car": "NS Mountain Car",
    "mountain_car_vp": "Mountain Car VP",
}

#: Agents of Table 2, in the paper's column order.
AGENTS: tuple[str, ...] = ("rule_gen0", "rule_final", "sarsa_full", "sarsa_partial")

#: Optional extra agents: Table 4's rule (compared with "Rule (Gen 100)") and full-state SARSA with
#: the replacing traces of Sutton's code (compared with "SARSA (full)"); see docs/semantics.md.
EXTRA_AGENTS: tuple[str, ...] = ("rule_profile_gen0", "rule_profile", "rule_paper", "sarsa_full_replacing")

AGENT_LABELS: dict[str, str] = {
    "rule_gen0": "Rule (Gen 0)",
    "rule_final": "Rule (Gen 100)",
    "sarsa_full": "SARSA (full)",
    "sarsa_partial": "SARSA (partial)",
    "rule_paper": "Rule (Table 4 weights)",
    "rule_profile_gen0": "Rule (Gen 0), per-task profile",
    "rule_profile": "Rule (best), per-task profile",
    "sarsa_full_replacing": "SARSA (full, replacing traces, no collisions)",
}

#: Which paper column an agent is compared against (identity unless listed).
PAPER_COLUMN_FOR_AGENT: dict[str, str] = {"rule_paper": "rule_final", "sarsa_full_replacing": "sarsa_full",
                                          "rule_profile_gen0": "rule_gen0", "rule_profile": "rule_final"}

#: Table 2 of the paper: task -> agent -> average return per episode per trial.
TABLE2: dict[str, dict[str, float]] = {
    "mountain_car": {"rule_gen0": -158.0, "rule_final": -104.0, "sarsa_full": -103.6, "sarsa_partial": -143.2},
    "acrobot": {"rule_gen0": -179.9, "rule_final": -74.0, "sarsa_full": -67.8, "sarsa_partial": -77.3},
    "cart_pole": {"rule_gen0": 457.4, "rule_final": 100_000.0, "sarsa_full": 99_800.0, "sarsa_partial": 415.2},
    "ns_mountain_car": {"rule_gen0": -730.2, "rule_final": -219.8, "sarsa_full": -423.6, "sarsa_partial": -634.6},
}

#: Table 4 (Appendix B): the final evolved Eq. 3 rules, weights in the order pre, post, theta, r, bias, out.
TABLE4: dict[str, tuple[float, ...]] = {
    "mountain_car": (0.397, -0.768, -0.423, -0.083, 0.391, 0.027),
    "acrobot": (-0.036, 0.115, -0.113, -0.118, 2.077, 0.066),
    "cart_pole": (19.139, -14.770, -29.677, 12.448, -38.158, -2.903),
    "ns_mountain_car": (0.043, 0.338, -0.451, 0.633, 0.921, -0.191),
}

#: The paper reports p < 0.001 for rule_final vs. both SARSA variants in every task.
PAPER_P_BOUND: float = 0.001

#: Difficulty levels of Table 1 and their gravity parameter p.
LEVELS: tuple[str, ...] = ("easy", "medium", "hard")
LEVEL_P: dict[str, float] = {"easy": 0.0, "medium": 0.5, "hard": 1.0}

#: Domains of Table 1, in the paper's row order.
TABLE1_DOMAINS: tuple[str, ...] = ("mountain_car", "mountain_car_vp")

#: Table 1 of the paper: (domain, level) -> best cumulative reward found with SARSA(lambda).
TABLE1: dict[tuple[str, str], float] = {
    ("mountain_car", "easy"): -44.0,
    ("mountain_car", "medium"): -101.0,
    ("mountain_car", "hard"): -141.0,
    ("mountain_car_vp", "easy"): -62.0,
    ("mountain_car_vp", "medium"): -111.0,
    ("mountain_car_vp", "hard"): -159.0,
}

#: Table 2 averages over the last N episodes of each trial: 200 of 1000 in the
#: stationary tasks, 500 of 3000 in the NS mountain car task.
DEFAULT_LAST_EPISODES: int = 200
LAST_EPISODES: dict[str, int] = {"ns_mountain_car": 500}

#: Figure 1 shows the first 600 NS mountain car episodes; Figure 2A the first 1500.
FIGURE1_EPISODES: dict[str, int] = {"ns_mountain_car": 600}
FIGURE2A_EPISODES: int = 1500

#: Figure 2B level labels by difficulty p.
GEN_LEVEL_LABELS: dict[float, str] = {0.0: "E", 0.25: "E-M", 0.5: "M", 0.75: "M-H", 1.0: "H"}


#: Section 3.5's fitness window: (episodes of a fitness trial, the last ones it averages): episodes 8-10 of 10 on
#: the stationary tasks, all 350 on the NS task. The report reads the test over the same episodes.
FITNESS_WINDOW: dict[str, tuple[int, int]] = {"mountain_car": (10, 3), "acrobot": (10, 3), "cart_pole": (10, 3),
                                              "mountain_car_vp": (10, 3), "ns_mountain_car": (350, 350)}

#: The test curve's first episodes, shown beside the last ones, so a drift after the fitness's horizon is visible.
FIRST_EPISODES: int = 50


def fitness_window(task: str) -> tuple[int, int]:
    """``(first, stop)``: the 0-based episodes of a test trial that Section 3.5's fitness scores for ``task``."""
    episodes, last = FITNESS_WINDOW.get(str(task), (10, 3))
    return episodes - last, episodes


def last_episodes(task: str) -> int:
    """Window (number of final episodes) Table 2 averages over for ``task``."""
    return LAST_EPISODES.get(str(task), DEFAULT_LAST_EPISODES)


def task_label(task: str) -> str:
    return TASK_LABELS.get(str(task), str(task))


def agent_label(agent: str) -> str:
    return AGENT_LABELS.get(str(agent), str(agent))


def table2_value(task: str, agent: str) -> float:
    """The paper's Table 2 cell for (task, agent); NaN where the paper has none."""
    column = PAPER_COLUMN_FOR_AGENT.get(str(agent), str(agent))
    return TABLE2.get(str(task), {}).get(column, math.nan)


def table1_value(domain: str, level: str) -> float:
    """The paper's Table 1 cell for (domain, level); NaN where the paper has none."""
    return TABLE1.get((str(domain), str(level)), math.nan)


def level_label(p: float) -> str:
    """Short label (E, E-M, M, M-H, H) for a difficulty p; ``p=<value>`` otherwise."""
    for value, label in GEN_LEVEL_LABELS.items():
        if math.isclose(float(p), value, abs_tol=1e-9):
            return label
    return f"p={float(p):g}"
