"""Table 2 over runs (seeds): median [min, max] per cell, the per-run U-tests, generations reached."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from plasticrl.report import write_report
from plasticrl.report.tables import table2_long, rule_vs_sarsa
from plasticrl.analysis.stats import rank_biserial, run_values


def runs_online(rule_levels, sarsa_level=-150.0, trials=30, episodes=4, task="mountain_car"):
    """rule_final runs at the given levels (trial k of run r returns level + 0.1 k each episode) and one SARSA run."""
    frames = []
    for seed, level in enumerate(rule_levels):
        for k in range(trials):
            frames.append(pd.DataFrame({"agent": "rule_final", "task": task, "seed": seed, "run": f"r{seed}", "trial": k,
                                        "episode": np.arange(episodes), "return": level + 0.1 * k}))
    for k in range(trials):
        frames.append(pd.DataFrame({"agent": "sarsa_full", "task": task, "seed": 0, "run": "sarsa", "trial": k,
                                    "episode": np.arange(episodes), "return": sarsa_level + 0.1 * k}))
    return pd.concat(frames, ignore_index=True)


def test_run_values_and_the_long_table_are_median_min_max_over_runs():
    df = runs_online([-100.0, -120.0, -110.0])
    vals = run_values(df, last=2).set_index(["agent", "run"])["value"]
    assert vals[("rule_final", "r1")] == pytest.approx(-120.0 + 0.1 * 29 / 2)
    long = table2_long(df, last=2).set_index("agent")
    off = 0.1 * 29 / 2  # the mean of 0.1 k over 30 trials
    assert long.loc["rule_final", "runs"] == 3
    assert long.loc["rule_final", ["median", "min", "max"]].tolist() == pytest.approx([-110 + off, -120 + off, -100 + off])
    assert long.loc["rule_final", "paper"] == -104.0
    assert long.loc["rule_final", "gap"] == pytest.approx((-110 + off + 104) / 104)
    assert long.loc["sarsa_full", "runs"] == 1


def test_generation_label_names_what_ran():
    df = runs_online([-100.0, -120.0])
    evo = pd.DataFrame({"task": "mountain_car", "run": ["r0"] * 30 + ["r1"] * 30, "trial": 0,
                        "generation": list(range(30)) * 2})
    assert table2_long(df, evo, last=2).set_index("agent").loc["rule_final", "label"] == "Rule (Gen 30)"
    evo.loc[evo["run"] == "r1", "generation"] += 70
    assert table2_long(df, evo, last=2).set_index("agent").loc["rule_final", "label"] == "Rule (Gen 30-100)"
    assert table2_long(df, last=2).set_index("agent").loc["rule_final", "label"] == "Rule (Gen 100)"  # no evolution table


def test_rule_vs_sarsa_per_run_against_scipy_with_direction_and_effect():
    # run 0 above SARSA, run 1 below, run 2 overlapping it (same spread, shifted by 0.5: not significant)
    df = runs_online([-100.0, -200.0, -149.5])
    t = rule_vs_sarsa(df, last=2).set_index("sarsa").loc["sarsa_full"]
    assert t["runs"] == 3 and t["better"] == 1 and t["worse"] == 1
    assert t["direction"] == "ours better in 1/3 runs, worse in 1/3, not significant in 1/3"
    x = -149.5 + 0.1 * np.arange(30)
    y = -150.0 + 0.1 * np.arange(30)
    u, p = stats.mannwhitneyu(x, y, alternative="two-sided")
    p_all = [stats.mannwhitneyu(lvl + 0.1 * np.arange(30), y, alternative="two-sided").pvalue for lvl in (-100, -200, -149.5)]
    assert t["p_runs"] == pytest.approx(np.median(p_all)) and t["p_runs_max"] == pytest.approx(p) and p > 0.001
    assert t["effect"] == pytest.approx(rank_biserial(u, 30, 30)) and t["effect_max"] == 1.0 and t["effect_min"] == -1.0
    # the paper's reading pools the 2 x 30 episode returns: more samples, smaller p for the same data
    x_ep = np.repeat(x, 2)
    assert stats.mannwhitneyu(x_ep, np.repeat(y, 2), alternative="two-sided").pvalue < p
    one = rule_vs_sarsa(runs_online([-100.0]), last=2).iloc[0]
    assert one["direction"] == "ours better" and one["effect"] == 1.0
    assert one["p_floor"] == pytest.approx(stats.mannwhitneyu(np.arange(30) + 30, np.arange(30)).pvalue)
    assert one["p_floor"] < 0.001
    few = rule_vs_sarsa(runs_online([-100.0], trials=5), last=2).iloc[0]
    assert few["direction"] == "not significant" and few["p_floor"] == pytest.approx(2 / 252)  # exact: 2 / C(10, 5)


def test_rank_biserial_closed_form():
    assert rank_biserial(900.0, 30, 30) == 1.0 and rank_biserial(0.0, 30, 30) == -1.0
    assert rank_biserial(450.0, 30, 30) == 0.0


def test_report_shows_median_min_max_and_both_p_values(tmp_path):
    df = runs_online([-100.0, -120.0, -110.0])
    text = write_report(tmp_path, df).read_text()
    assert "-108.5 [-118.5, -98.5]" in text  # median [min, max] over 3 runs, last 200 = all 4 episodes
    assert "ours better in 3/3 runs" in text
    assert "p pooled episodes (paper's reading)" in text and "p per run (trial means)" in text
    assert (tmp_path / "table2_runs.parquet").exists() and (tmp_path / "tests.parquet").exists()


def test_runs_table_counts_episodes_per_trial_not_summed_over_runs():
    from plasticrl.report.report import _runs_table

    t = _runs_table(runs_online([-100.0, -120.0, -110.0], trials=2, episodes=5)).set_index("agent")
    assert t.loc["Rule (Gen 100)", ["runs", "trials per run", "episodes per trial"]].tolist() == [3, 2, 5]
    assert t.loc["SARSA (full)", ["runs", "trials per run", "episodes per trial"]].tolist() == [1, 2, 5]
    evo = pd.DataFrame({"task": "mountain_car", "run": ["r0", "r1", "r2"] * 30, "trial": 0, "generation": np.repeat(range(30), 3)})
    assert "Rule (Gen 30)" in _runs_table(runs_online([-100.0, -120.0, -110.0], trials=2, episodes=5), evo)["agent"].tolist()


def test_figure1_legend_names_the_generations_that_ran(tmp_path, monkeypatch):
    from plasticrl.report import figures

    df = runs_online([-100.0], trials=2, episodes=5)
    evo = pd.DataFrame({"task": "mountain_car", "run": "r0", "trial": 0, "generation": range(30), "best": -150.0})
    seen = []
    real = figures._plot_online
    monkeypatch.setattr(figures, "_plot_online", lambda ax, onl, n=None, labels=None: (seen.append(labels), real(ax, onl, n, labels)))
    figures.figure1(evo, df, tmp_path / "f.png")
    assert seen == [{"rule_final": "Rule (Gen 30)", "sarsa_full": "SARSA (full)"}]


def test_the_protocol_grid_summary_reads_each_run_folder_as_its_tables_say(tmp_path):
    """`python -m plasticrl.report protocol`: one cells.csv row per run folder, each value against the run's own
    tables, and a U-test row per factor."""
    from omegaconf import OmegaConf

    from plasticrl.jobs.experiment import prepare
    from plasticrl.report.__main__ import main as report_main

    from .conftest import compose_cfg

    small = ["task=mountain_car", "evolution.trials=2", "evolution.generations=3", "optimizer.population=8",
             "evaluation.trials=2", "evaluation.episodes=12", "evaluation.progress=false", "task.max_steps=150"]
    cells = {("jmlr", "best_ever"): [], ("cosyne11", "validated"): ["evolution.validation.candidates=2",
                                                                     "evolution.validation.trials=2"]}
    for (scheme, select), extra in cells.items():
        for seed in (0, 1):
            overrides = [*small, f"optimizer.scheme={scheme}", f"evolution.select={select}", f"seed={seed}", *extra]
            out = tmp_path / scheme / "mountain_car" / f"{scheme}_{select}" / f"s{seed}"  # two roots: jmlr/, cosyne11/
            cfg = compose_cfg(*overrides)
            prepare(cfg.copy()).run(out)
            (out / ".hydra").mkdir()
            OmegaConf.save(cfg, out / ".hydra" / "config.yaml")
            OmegaConf.save(OmegaConf.create(overrides), out / ".hydra" / "overrides.yaml")
    # one root's cells, committed; the other root's runs join them later (--add), a run already there replaced
    assert report_main(["protocol", str(tmp_path / "jmlr"), "--out", str(tmp_path / "first")]) == 0
    first = pd.read_csv(tmp_path / "first" / "cells.csv")
    assert len(first) == 2 and set(first["scheme"]) == {"jmlr"}
    stale = first.assign(scheme="cosyne11", select="validated", last=1.0).iloc[:1]  # seed 0 of the other cell, stale
    pd.concat([first, stale]).to_csv(tmp_path / "first" / "cells.csv", index=False)
    assert report_main(["protocol", str(tmp_path / "first" / "cells.csv"), "--add", str(tmp_path / "cosyne11"),
                        "--out", str(tmp_path / "sum")]) == 0
    got = pd.read_csv(tmp_path / "sum" / "cells.csv")
    assert len(got) == 4 and set(got["scheme"]) == {"jmlr", "cosyne11"} and 1.0 not in set(got["last"])
    for row in got.itertuples():
        run = tmp_path / row.scheme / "mountain_car" / f"{row.scheme}_{row.select}" / f"s{row.seed}"
        online = pd.read_parquet(run / "online.parquet")
        final = online[online["agent"] == "rule_final"]
        assert row.last == pytest.approx(final[final["episode"] >= 12 - 12].groupby("trial")["return"].mean().mean())
        assert row.fitness_window == pytest.approx(final[final["episode"].between(7, 9)].groupby("trial")["return"].mean().mean())
        evo = pd.read_parquet(run / "evolution.parquet")
        assert row.train_evaluations == evo["evaluations"].sum()
        if row.select == "validated":
            val = pd.read_parquet(run / "validation.parquet")
            assert row.validation_mean == pytest.approx(val["val_mean"].max()) and row.validation_trials == 2 * 2 * 2
            assert row.train_evaluations == 2 * (8 + 12 + 12)  # cosyne11: m, then 1.5 m
        else:
            assert np.isnan(row.validation_mean) and row.train_evaluations == 2 * 3 * 8
        assert row.command.startswith("plasticrl task=mountain_car") and f"seed={row.seed}" in row.command
    md = (tmp_path / "sum" / "protocol.md").read_text()
    assert "| mountain_car | select |" not in md  # each factor needs both levels under the other held
    assert "| mountain_car | jmlr | best_ever | 2 |" in md and "| mountain_car | cosyne11 | validated | 2 |" in md


def _protocol_cells(values: dict) -> pd.DataFrame:
    rows = [{"task": task, "scheme": scheme, "select": select, "tag": "", "seed": s, "last": v}
            for (scheme, select, task), vs in values.items() for s, v in enumerate(vs)]
    return pd.DataFrame(rows)


def test_the_default_protocol_is_chosen_worst_gap_first_with_cart_poles_unreachable_cell_a_tie():
    """The criterion of docs/semantics.md ("Choosing the default protocol"), against gaps worked by hand:
    paper -104 / -74 / 100,000. Baseline: 21.7%, 47.4%, 99.646%; candidate: 0.0%, 15.5%, 99.660%. By the
    worst gap alone the baseline wins by 0.014 points of cart pole's noise; with gaps within 1 point equal,
    the next worst decides (47.4% against 15.5%)."""
    from plasticrl.report.protocol import choose_protocol, choice_markdown

    c = _protocol_cells({("jmlr", "best_ever", "mountain_car"): [-126.6] * 3, ("jmlr", "best_ever", "acrobot"): [-109.1] * 3,
                         ("jmlr", "best_ever", "cart_pole"): [398.0, 292.0, 353.8],
                         ("cosyne11", "validated", "mountain_car"): [-104.0, -105.0, -104.0],
                         ("cosyne11", "validated", "acrobot"): [-62.5] * 3,
                         ("cosyne11", "validated", "cart_pole"): [350.0, 312.0, 340.0]})
    choice, table = choose_protocol(c)
    assert choice == ("cosyne11", "validated")
    assert table.loc[0, "acrobot"] == pytest.approx(11.5 / 74) and table.loc[1, "cart_pole"] == pytest.approx(99646.2 / 100000)
    assert list(table["holds"]) == [1, 0]  # mountain car within 5%, nothing else
    assert choose_protocol(c, tie=1e-9)[0] == ("jmlr", "best_ever")
    assert "Chosen: `optimizer.scheme=cosyne11 evolution.select=validated`" in choice_markdown(c)
    # a full tie keeps the baseline, whatever the order of the rows
    same = _protocol_cells({("cosyne11", "best_ever", "mountain_car"): [-110.0] * 3,
                            ("jmlr", "best_ever", "mountain_car"): [-110.0] * 3})
    assert choose_protocol(same)[0] == ("jmlr", "best_ever")
    # a protocol short of seeds on a task another covers is no candidate; with no task covered, no choice
    short = pd.concat([c, _protocol_cells({("jmlr", "validated", "mountain_car"): [-104.0] * 3,
                                           ("jmlr", "validated", "acrobot"): [-74.0] * 3,
                                           ("jmlr", "validated", "cart_pole"): [100000.0] * 2})])
    assert set(zip(*choose_protocol(short)[1][["scheme", "select"]].to_numpy().T)) == {("cosyne11", "validated"), ("jmlr", "best_ever")}
    assert "Not yet judged, short of 3 seeds (seeds so far): jmlr, validated (cart_pole: 2)." in choice_markdown(short)
    none, empty = choose_protocol(c, min_seeds=4)
    assert none is None and empty.empty


def test_the_baseline_cells_come_from_the_committed_reproduction_only_where_the_grid_lacks_them():
    from plasticrl.report.protocol import baseline_cells

    from .conftest import ROOT

    seeds = pd.read_csv(ROOT / "docs" / "results" / "reproduce" / "paper" / "table2_seeds.csv")
    grid = pd.read_csv(ROOT / "docs" / "results" / "protocol" / "cells.csv")
    base = baseline_cells(seeds, grid)
    assert set(base["task"]) == set(seeds["task"]) - {"mountain_car", "acrobot"}  # the grid ran those under the baseline
    cp = base[base["task"] == "cart_pole"].sort_values("seed")
    assert list(cp["last"]) == [398.0, 292.0, 353.8333333333333] and set(cp["scheme"] + "/" + cp["select"]) == {"jmlr/best_ever"}
    # the grid's own mountain car seeds 0-2 under the baseline are the reproduction's values (so either source agrees)
    mine = grid[(grid["task"] == "mountain_car") & (grid["scheme"] == "jmlr") & (grid["select"] == "best_ever") & (grid["seed"] < 3)]
    theirs = seeds[(seeds["task"] == "mountain_car") & (seeds["agent"] == "rule_final") & (seeds["reading"] == "default")]
    assert sorted(mine["last"]) == sorted(theirs["value"])
