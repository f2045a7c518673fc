"""Tests of the report layer (plasticrl.report): tables, figures, report.md and redraw."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from matplotlib import image as mpimg
from scipy import stats

from plasticrl.errors import ConfigError
from plasticrl.analysis import paper
from plasticrl.report import figures
from plasticrl.report.report import find_inputs, part_costs, redraw, write_report
from plasticrl.analysis.stats import per_trial_means
from plasticrl.report.tables import (
    format_number,
    format_p,
    mann_whitney,
    table1_view,
    table2,
    to_markdown,
)


def online(rows) -> pd.DataFrame:
    """Online table from (agent, task, trial, [returns of episodes 0, 1, ...]) tuples."""
    frames = [
        pd.DataFrame({"agent": agent, "task": task, "trial": trial, "episode": np.arange(len(returns)),
                      "return": np.asarray(returns, dtype=float), "steps": np.abs(np.asarray(returns)).astype(int)})
        for agent, task, trial, returns in rows
    ]
    return pd.concat(frames, ignore_index=True).astype({"agent": "category", "task": "category"})


@pytest.fixture
def small_online() -> pd.DataFrame:
    # rule_final, mountain car: last-2 means are -101 (trial 0) and -92 (trial 1).
    return online([
        ("rule_final", "mountain_car", 0, [-200, -150, -100, -102]),
        ("rule_final", "mountain_car", 1, [-300, -250, -90, -94]),
        ("sarsa_full", "mountain_car", 0, [-500, -400, -110, -130]),
    ])


# --------------------------------------------------------------------------- per-trial means


def test_per_trial_means_last_n_by_hand(small_online):
    shuffled = small_online.sample(frac=1.0, random_state=0)  # row order must not matter
    means = per_trial_means(shuffled, last=2).set_index(["agent", "task", "trial"])["mean_return"]
    assert means[("rule_final", "mountain_car", 0)] == pytest.approx((-100 - 102) / 2)
    assert means[("rule_final", "mountain_car", 1)] == pytest.approx((-90 - 94) / 2)
    assert means[("sarsa_full", "mountain_car", 0)] == pytest.approx(-120.0)


def test_per_trial_means_default_windows_per_task():
    df = online([
        ("rule_final", "mountain_car", 0, -np.arange(300.0)),      # last 200: episodes 100..299
        ("rule_final", "ns_mountain_car", 0, -np.arange(600.0)),   # last 500: episodes 100..599
        ("rule_final", "acrobot", 0, [-5.0, -7.0]),                # shorter than the window: all
    ])
    got = per_trial_means(df).set_index("task")
    assert got.loc["mountain_car", "mean_return"] == pytest.approx(-np.arange(100, 300).mean())
    assert got.loc["mountain_car", "episodes"] == 200
    assert got.loc["ns_mountain_car", "mean_return"] == pytest.approx(-np.arange(100, 600).mean())
    assert got.loc["ns_mountain_car", "episodes"] == 500
    assert got.loc["acrobot", "mean_return"] == pytest.approx(-6.0)
    assert isinstance(got.reset_index()["agent"].dtype, pd.CategoricalDtype)


def test_bad_inputs_raise_config_error(small_online):
    with pytest.raises(ConfigError, match="last"):
        per_trial_means(small_online, last=0)
    with pytest.raises(ConfigError, match="online"):
        per_trial_means(small_online.drop(columns="return"))
    with pytest.raises(ConfigError, match="samples"):
        table2(small_online, samples="both")


# --------------------------------------------------------------------------- Table 2


def test_table2_means_paper_values_and_missing_agents(small_online):
    t2 = table2(small_online, last=2).set_index("task")
    assert list(t2.index[:4]) == list(paper.TASKS)
    mc = t2.loc["mountain_car"]
    assert mc["rule_final"] == pytest.approx((-101 + -92) / 2)
    assert mc["sarsa_full"] == pytest.approx(-120.0)
    assert mc["rule_final_paper"] == -104.0 and mc["sarsa_partial_paper"] == -143.2
    assert math.isnan(mc["rule_gen0"]) and math.isnan(mc["sarsa_partial"])  # agents not run
    assert math.isnan(mc["U_vs_sarsa_partial"]) and math.isnan(mc["p_vs_sarsa_partial"])
    assert not math.isnan(mc["p_vs_sarsa_full"])
    # tasks that were not run: NaN ours, paper values kept
    assert t2.loc["cart_pole", "rule_final_paper"] == 100_000.0
    assert math.isnan(t2.loc["cart_pole", "rule_final"])
    assert t2.loc["ns_mountain_car", "window"] == 2
    assert "rule_paper" not in t2.columns


def test_table2_rule_paper_column_and_empty_input(small_online):
    extra = online([("rule_paper", "acrobot", 0, [-70.0, -72.0])])
    t2 = table2(pd.concat([small_online, extra], ignore_index=True)).set_index("task")
    assert t2.loc["acrobot", "rule_paper"] == pytest.approx(-71.0)
    assert t2.loc["acrobot", "rule_paper_paper"] == paper.TABLE2["acrobot"]["rule_final"]
    empty = table2(small_online.iloc[0:0])
    assert len(empty) == 4 and empty[["rule_final", "p_vs_sarsa_full"]].isna().all().all()


def test_mann_whitney_u_by_hand():
    u, p = mann_whitney([1, 2, 3], [4, 5, 6])
    assert u == 0.0  # no x exceeds any y
    assert p == pytest.approx(stats.mannwhitneyu([1, 2, 3], [4, 5, 6], alternative="two-sided").pvalue)
    assert p == pytest.approx(0.1)  # exact: 2 of the C(6,3) = 20 orderings are this extreme
    u, _ = mann_whitney([4, 5, 6], [1, 2, 3])
    assert u == 9.0
    # ties: x=1 beats none; each x=2 ties y=2 (1/2) and loses to 3, 4 -> U = 0 + 0.5 + 0.5
    u, p = mann_whitney([1, 2, 2], [2, 3, 4])
    assert u == 1.0
    assert p == pytest.approx(stats.mannwhitneyu([1, 2, 2], [2, 3, 4], alternative="two-sided").pvalue)
    assert all(math.isnan(v) for v in mann_whitney([], [1.0]))


def test_table2_u_from_episodes_and_from_trials():
    df = online([
        ("rule_final", "acrobot", 0, [1, 2, 3]),
        ("sarsa_full", "acrobot", 0, [4, 5, 6]),
        ("rule_final", "cart_pole", 0, [1, 2, 2]),
        ("sarsa_partial", "cart_pole", 0, [2, 3, 4]),
        # pooled episodes [0, 10] vs [4, 6]: 10 beats both -> U = 2; trial means 5 vs 5: a tie -> U = 0.5
        ("rule_final", "mountain_car", 0, [0, 10]),
        ("sarsa_full", "mountain_car", 0, [4, 6]),
    ])
    t2 = table2(df, last=3).set_index("task")
    assert t2.loc["acrobot", "U_vs_sarsa_full"] == 0.0
    assert t2.loc["acrobot", "p_vs_sarsa_full"] == pytest.approx(0.1)
    assert t2.loc["cart_pole", "U_vs_sarsa_partial"] == 1.0
    assert t2.loc["mountain_car", "U_vs_sarsa_full"] == 2.0
    by_trial = table2(df, last=3, samples="trials").set_index("task")
    assert by_trial.loc["mountain_car", "U_vs_sarsa_full"] == 0.5
    assert by_trial.attrs["samples"] == "trials"


# --------------------------------------------------------------------------- Table 1, Markdown


def test_table1_view():
    t1 = pd.DataFrame({
        "domain": ["mountain_car", "mountain_car", "mountain_car_vp"],
        "level": ["easy", "easy", "hard"],
        "p": [0.0, 0.0, 1.0],
        "sarsa_best": [-50.0, -45.0, -170.0],
        "exact_optimum": [-43.0, -43.0, -158.0],
    })
    view = table1_view(t1).set_index(["domain", "level"])
    assert len(view) == 6
    assert view.loc[("mountain_car", "easy"), "sarsa_best"] == -45.0  # best of concatenated runs
    assert view.loc[("mountain_car", "easy"), "paper"] == -44.0
    assert view.loc[("mountain_car", "easy"), "exact_optimum"] == -43.0
    assert view.loc[("mountain_car_vp", "hard"), "paper"] == -159.0
    assert math.isnan(view.loc[("mountain_car", "hard"), "sarsa_best"])
    assert view.loc[("mountain_car", "hard"), "p"] == 1.0


def test_format_number_and_markdown():
    assert format_number(100_000.0, compact=True) == "100k"
    assert format_number(99_800.0, compact=True) == "99.8k"
    assert format_number(100_000.0) == "100000.0"
    assert format_number(-103.64) == "-103.6"
    assert format_number(200) == "200"
    assert format_number(float("nan")) == ""
    assert format_p(0.0) == "<1e-300" and format_p(0.0123456) == "0.0123"
    md = to_markdown(pd.DataFrame({"name": ["a|b", "c"], "value": [1.25, float("nan")], "p_x": [1e-5, 0.5]}))
    lines = md.strip().split("\n")
    assert len(lines) == 4
    assert lines[0].startswith("| name") and "p_x" in lines[0]
    assert set(lines[1]) <= set("|-:") and lines[1].endswith(":|")
    assert "a\\|b" in lines[2] and "1.2" in lines[2] and "1e-05" in lines[2]


# --------------------------------------------------------------------------- figures


def evolution(tasks=("mountain_car", "acrobot"), trials=3, generations=5) -> pd.DataFrame:
    rng = np.random.default_rng(1)
    rows = [
        {"task": t, "trial": k, "generation": g, "best": -200.0 + 10 * g + rng.normal(), "mean": -300.0,
         "worst": -1000.0, "evaluations": 50, "wall_s": 0.5}
        for t in tasks for k in range(trials) for g in range(generations)
    ]
    return pd.DataFrame(rows).astype({"task": "category"})


def png_shape(path) -> tuple[int, int]:
    img = mpimg.imread(path)
    return img.shape[1], img.shape[0]


def test_figure1_size(tmp_path, small_online):
    onl = pd.concat([small_online, online([("rule_gen0", "acrobot", 0, [-1.0, -2.0])])], ignore_index=True)
    path = figures.figure1(evolution(), onl, tmp_path / "f1.png")
    assert path.stat().st_size > 0
    assert png_shape(path) == figures.figure1_size_px(2) == (1000, 500)
    only_online = figures.figure1(None, small_online, tmp_path / "f1b.png")
    assert png_shape(only_online) == figures.figure1_size_px(1)


def test_figure2_sizes(tmp_path):
    schedule = np.tile(np.repeat([0.0, 0.5, 0.0, 1.0, 0.5, 1.0], 50), 10)
    ns = online([(a, "ns_mountain_car", k, -np.linspace(900, 200, 1600)) for a in ("rule_final", "sarsa_full")
                 for k in range(2)])
    path = figures.figure2a(ns, schedule, tmp_path / "f2a.png")
    assert path.stat().st_size > 0 and png_shape(path) == figures.FIGURE2_SIZE_PX == (1000, 400)
    levels = np.repeat([0.0, 0.25, 0.5, 0.75, 1.0] * 4 + [0.0], 10)
    gen = online([("rule_final", "ns_mountain_car", k, -np.linspace(300, 150, 210)) for k in range(2)])
    path = figures.figure2b(gen, pd.Series(levels), tmp_path / "f2b.png")
    assert path.stat().st_size > 0 and png_shape(path) == figures.FIGURE2_SIZE_PX
    assert paper.level_label(0.25) == "E-M" and paper.level_label(0.75) == "M-H"


# --------------------------------------------------------------------------- report, redraw


def paper_like_online(trials=3, episodes=6) -> pd.DataFrame:
    """Every agent of every task returns (about) the paper's Table 2 value."""
    rng = np.random.default_rng(2)
    return online([
        (agent, task, k, value + rng.normal(0.0, 1.0, episodes))
        for task, cells in paper.TABLE2.items() for agent, value in cells.items() for k in range(trials)
    ])


def test_write_report_contains_paper_values_and_p_values(tmp_path):
    onl = paper_like_online()
    t1 = pd.DataFrame({"domain": ["mountain_car"], "level": ["easy"], "p": [0.0],
                       "sarsa_best": [-45.0], "exact_optimum": [-43.0]})
    gen = online([("rule_final", "ns_mountain_car", 0, -np.linspace(300, 150, 210))])
    report = write_report(
        tmp_path / "out", onl, evolution(paper.TASKS), t1, gen,
        p_schedule=np.repeat([0.0, 0.5], 3), gen_schedule=np.repeat([0.0, 0.25, 0.5, 0.75, 1.0] * 4 + [0.0], 10),
        meta={"trials": 3, "wall_s": 12.5, "evolution": {"generations": 5}},
    )
    text = report.read_text()
    for cells in paper.TABLE2.values():
        for value in cells.values():
            assert format_number(value, compact=True) in text
    assert "100k" in text and "99.8k" in text
    t2 = pd.read_parquet(tmp_path / "out" / "table2.parquet")
    assert isinstance(t2["task"].dtype, pd.CategoricalDtype)
    for col in ("p_vs_sarsa_full", "p_vs_sarsa_partial"):
        for p in t2[col]:
            assert format_p(p) in text
    assert "`evolution.generations`: 5" in text and "git commit" in text and "numpy" in text
    assert "pooled over all trials" in text
    assert "Within 5% of the paper" in text
    for name in ("figure1.png", "figure2a.png", "figure2b.png"):
        assert f"]({name})" in text and (tmp_path / "out" / name).stat().st_size > 0
    assert (tmp_path / "out" / "table1_comparison.parquet").exists()
    assert (tmp_path / "out" / "per_trial_means.parquet").exists()


def test_redraw_from_parquet_files(tmp_path):
    onl = paper_like_online()
    rules = onl[onl["agent"].astype(str).str.startswith("rule")]
    sarsa = onl[onl["agent"].astype(str).str.startswith("sarsa")]
    (tmp_path / "run1").mkdir()
    (tmp_path / "run2" / "nested").mkdir(parents=True)
    rules.to_parquet(tmp_path / "run1" / "online.parquet", index=False)
    evolution().to_parquet(tmp_path / "run1" / "evolution.parquet", index=False)
    sarsa.to_parquet(tmp_path / "run2" / "nested" / "online.parquet", index=False)

    inputs = find_inputs(str(tmp_path / "run*"))
    assert len(inputs["online"]) == 2 and len(inputs["evolution"]) == 1

    report = redraw(str(tmp_path / "run*"), tmp_path / "report")
    t2 = pd.read_parquet(tmp_path / "report" / "table2.parquet").set_index("task")
    assert t2.loc["acrobot", "rule_final"] == pytest.approx(-74.0, abs=1.0)
    assert t2.loc["acrobot", "sarsa_partial"] == pytest.approx(-77.3, abs=1.0)
    assert not math.isnan(t2.loc["acrobot", "p_vs_sarsa_full"])
    text = report.read_text()
    assert "run1" in text and "figure1.png" in text
    with pytest.raises(ConfigError, match="redraw"):
        redraw(tmp_path / "nothing_here", tmp_path / "report2")


def test_part_costs_sum_the_runs_that_ran_a_part_and_refuse_what_is_not_a_log(tmp_path):
    from plasticrl.runtime.io import log_part

    task_dir = tmp_path / "sweep" / "cart_pole"
    task_dir.mkdir(parents=True)
    log_part(task_dir, "cart_pole", "evolve", True, 100.04)       # a first run, cut off in the part (logged as 100.0)
    log_part(task_dir, "cart_pole", "evolve", True, 20.5)         # the resumed run finishes it
    log_part(task_dir, "cart_pole", "sarsa_full", True, 3.0)
    log_part(task_dir, "cart_pole", "evolve", False, 0.01)        # a third run finds it done
    got = part_costs(tmp_path / "sweep")
    assert got.to_dict("records") == [{"task": "cart_pole", "part": "evolve", "runs": 2, "wall_s": 120.5},
                                      {"task": "cart_pole", "part": "sarsa_full", "runs": 1, "wall_s": 3.0}]
    assert part_costs(tmp_path / "elsewhere").empty
    (task_dir / "parts.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ConfigError, match="parts.csv: not a parts log"):
        part_costs(tmp_path / "sweep")
    (task_dir / "parts.csv").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ConfigError, match="parts.csv: not a parts log"):
        part_costs(tmp_path / "sweep")


# --------------------------------------------------------------------------- the reproduction's README blocks


def test_the_reproductions_readme_blocks_come_from_its_committed_csvs(tmp_path):
    """README's "Where the reproduction stands" and its cost table are drawn from docs/results/reproduce/paper/'s
    table2.csv and cost.csv: Table 2's task and agent order, the cells as median [min, max] (seeds), the paper's
    number; every part's wall, the total, and the five-seed estimate computed here by hand."""
    from plasticrl.report.docs import GENERATORS

    d = tmp_path / "reproduce" / "paper"
    d.mkdir(parents=True)
    cols = ["task", "agent", "reading", "budget", "seeds", "median", "min", "max", "paper"]
    pd.DataFrame([
        ["cart_pole", "rule_profile", "onehot3", "10 x 100, cap 100000", 3, 40012.8, 16700.0, 63300.0, 100000.0],
        ["cart_pole", "rule_final", "default", "10 x 100, cap 100000", 3, 353.8, 292.0, 398.0, 100000.0],
        ["mountain_car", "sarsa_partial", "-", "cap 1000", 3, -151.7, -155.0, -149.0, -143.2],
        ["mountain_car", "rule_gen0", "default", "10 x 100, cap 1000", 3, -170.0, -190.0, -160.0, -158.0],
    ], columns=cols).to_csv(d / "table2.csv", index=False)
    body = GENERATORS["reproduce/table2"](tmp_path).splitlines()[2:]  # below the header and its rule
    assert [line.split("|")[1].strip() for line in body] == ["Mountain Car", "Mountain Car", "Cart Pole", "Cart Pole"]
    assert "Gen 0" in body[0] and "SARSA (partial)" in body[1] and "per-task profile" in body[3]
    assert "353.8 [292.0, 398.0] (3)" in body[2] and "default" in body[2] and "100k" in body[2]
    assert "onehot3" in body[3] and "-143.2" in body[1].replace("−", "-")

    walls = {("cart_pole", "evolve"): 1865.1, ("cart_pole", "evolve_s1"): 1089.5, ("cart_pole", "evolve_s2"): 1169.9,
             ("cart_pole", "profile"): 12000.0, ("mountain_car", "evolve"): 60.0, ("mountain_car", "evolve_s1"): 40.0,
             ("mountain_car", "evolve_s2"): 50.0, ("mountain_car", "sarsa_full"): 500.0}
    pd.DataFrame([[t, p, 1, w] for (t, p), w in walls.items()], columns=["task", "part", "runs", "wall_s"]).to_csv(
        d / "cost.csv", index=False)
    text = GENERATORS["reproduce/cost"](tmp_path)
    assert text.index("Mountain Car") < text.index("Cart Pole")  # Table 2's task order, not the file's
    assert f"In all {sum(walls.values()) / 3600:.2f} core-hours" in text
    more = 2 * (1169.9 + 12000.0 / 3) + 2 * 50.0  # two more seeds: the median cell and a third of the profile, per task
    assert f"about {more / 3600:.1f} core-hours" in text
    assert "profile 3.33 h" in text and "sarsa_full 8.3 min" in text

    (d / "cost.csv").unlink()
    with pytest.raises(ConfigError, match="cost.csv is missing"):
        GENERATORS["reproduce/cost"](tmp_path)


def test_the_reproductions_cells_are_compared_with_the_studys_runs_of_the_same_settings(tmp_path):
    """table2_seeds.csv's evolved values against cells.csv's, seed by seed: `default` is the study's uniform
    default; a value equal but for the last bits of summation counts as equal, a differing one is shown with the
    difference, a seed the study never ran says so; SARSA rows are not compared."""
    import shutil
    from pathlib import Path

    from plasticrl.report.docs import GENERATORS, study_choice

    committed = Path(__file__).resolve().parents[1] / "docs" / "results" / "study" / "cells.csv"
    (tmp_path / "study").mkdir()
    shutil.copy(committed, tmp_path / "study" / "cells.csv")
    cells = pd.read_csv(committed)
    cp = cells[(cells["task"] == "cart_pole") & (cells["scale"] == "paper") & (cells["reading"] == "onehot3")]
    s0 = cp[cp["seed"] == 0].iloc[0]
    default = study_choice(cells)[0]
    dm = cells[(cells["task"] == "mountain_car") & (cells["scale"] == "paper") & (cells["reading"] == default)
               & (cells["seed"] == 1)].iloc[0]
    d = tmp_path / "reproduce" / "paper"
    d.mkdir(parents=True)
    rows = [["cart_pole", "rule_profile_gen0", "onehot3", 0, "r", 30, s0["test_gen0"] * (1 + 1e-13)],  # summation's last bits
            ["cart_pole", "rule_profile", "onehot3", 0, "r", 30, s0["test_final"] + 0.5],
            ["mountain_car", "rule_final", "default", 1, "r", 30, dm["test_final"]],
            ["mountain_car", "rule_final", "default", 99, "r", 30, -120.0],
            ["mountain_car", "sarsa_full", "-", 0, "r", 30, -123.0]]
    pd.DataFrame(rows, columns=["task", "agent", "reading", "seed", "run", "trials", "value"]).to_csv(
        d / "table2_seeds.csv", index=False)
    lines = GENERATORS["reproduce/study"](tmp_path).splitlines()
    body = [[c.strip() for c in line.split("|")[1:-1]] for line in lines[2:] if line.startswith("|")]
    assert [r[:3] for r in body] == [["Mountain Car", f"{default} (default)", "1"], ["Mountain Car", f"{default} (default)", "99"],
                                     ["Cart Pole", "onehot3", "0"]]
    assert body[0][-1] == "equal" and body[1][-1] == "not run"
    assert body[2][4] == "equal" and "differs by +0.5" in body[2][6]
    assert lines[-1] == "2 of the 3 values the study also measured are equal to it (1 the study did not run)."


def test_horizon_values_read_the_fitness_window_and_the_first_50_episodes_by_hand():
    from plasticrl.report.report import horizon_values, table2_seeds

    a = -np.arange(1000.0)  # episode e returns -e
    b = np.full(1000, -5.0)
    ns = np.r_[np.full(350, -100.0), np.full(2650, -1.0)]
    df = online([("rule_final", "acrobot", 0, a), ("rule_final", "acrobot", 1, b), ("rule_final", "ns_mountain_car", 0, ns)])
    h = horizon_values(df).set_index(["task", "agent"])
    # Section 3.5 scores episodes 8-10 (0-based 7, 8, 9): trial 0 -8, trial 1 -5
    assert h.loc[("acrobot", "rule_final"), "fitness_window"] == pytest.approx((-8.0 + -5.0) / 2)
    assert h.loc[("acrobot", "rule_final"), "first_50"] == pytest.approx((-24.5 + -5.0) / 2)
    assert h.loc[("ns_mountain_car", "rule_final"), "fitness_window"] == -100.0  # all 350 episodes
    seeds = table2_seeds(df)
    assert list(seeds.columns[-2:]) == ["fitness_window", "first_50"]
    assert seeds.set_index("task").loc["acrobot", "value"] == pytest.approx(((-a[-200:]).mean() * -1 + -5.0) / 2)


def test_the_report_shows_each_evolved_rules_horizon(tmp_path):
    from plasticrl.report.report import horizon_table

    a = np.r_[np.full(7, -300.0), np.full(3, -104.0), np.full(990, -180.0)]  # holds the window, then drifts
    df = online([("rule_final", "mountain_car", 0, a), ("rule_final", "mountain_car", 1, a),
                 ("sarsa_full", "mountain_car", 0, np.full(1000, -110.0))])
    t = horizon_table(df)
    assert list(t["agent"]) == ["Rule (Gen 100)"]  # SARSA is not an evolved rule
    row = t.iloc[0]
    assert row["fitness window"] == "-104.0" and row["last"] == "-180.0"
    assert row["first 50"] == f"{(7 * -300 + 3 * -104 + 40 * -180) / 50:.1f}"
