"""The families grid (issue 22): the preset's cells, and the summary of a finished cell (plasticrl.report families)."""

import numpy as np

import plasticrl
from plasticrl.cli import sweep_jobs
from plasticrl.report.families import budget_line, collect, evaluations_to_best, families_table
from plasticrl.analysis.stats import per_trial_means

from .conftest import compose_cfg


def test_the_preset_sweeps_every_rule_optimiser_task_and_seed_at_one_budget():
    jobs, multirun = sweep_jobs(["+experiment=families"], None)
    assert multirun and len(jobs) == 4 * 3 * 2 * 3
    assert jobs[0][0] == "seed=0" and jobs[-1][0] == "seed=2"  # seeds slowest: a grid cut short holds whole seeds
    cells = {tuple(sorted(j)) for j in jobs}
    assert len(cells) == len(jobs)
    for opt in ("cosyne", "cmaes", "openai_es"):  # one population for every optimiser: equal evaluations per generation
        cfg = compose_cfg("+experiment=families", f"optimizer={opt}", "rule=abcd")
        assert cfg.optimizer.population == 200 and cfg.policy.output == "winner"
        assert (cfg.evolution.trials, cfg.evolution.generations, cfg.evaluation.trials, cfg.evaluation.episodes) == (10, 100, 30, 1000)


def test_a_cell_is_summarised_from_its_tables(tmp_path):
    d = tmp_path / "mountain_car" / "abcd_synapse" / "cosyne" / "s1"
    run = plasticrl.evolve("mountain_car", optimizer="cosyne", rule="abcd_synapse", seed=1, trials=2, generations=2,
                           optimizer__population=6, evaluation__trials=3, evaluation__episodes=4, evaluation__last=2,
                           task__max_steps=60, evaluation__kernel="scalar", progress=False, run_dir=d)
    cells, curves = collect(tmp_path)
    assert len(cells) == 1
    row = cells.iloc[0]
    assert (row.task, row.rule, row.optimizer, row.seed) == ("mountain_car", "abcd_synapse", "cosyne", 1)
    assert row.evaluations == 2 * 2 * 6 and row.evaluations_gen0 == 2 * 6 and row.n_weights == 75
    final = run.online[run.online.agent == "rule_final"]
    assert row.test_median == per_trial_means(final, 2)["mean_return"].median()
    assert row.train_fitness == max(run.evolution.best_ever)
    assert row.command.startswith("plasticrl +experiment=families task=mountain_car rule=abcd_synapse optimizer=cosyne seed=1")
    assert list(curves.evaluations) == [6, 12, 18, 24] and list(curves.trial_evaluations) == [6, 12, 6, 12]
    assert np.all(np.diff(curves.best_ever[:2]) >= 0)
    assert "abcd_synapse" in families_table(cells) and "(n=1)" in families_table(cells)
    ev = evaluations_to_best(curves)
    assert len(ev) == 2 and set(ev.evaluations_to_best) <= {6, 12}
    for t, g in curves.groupby("trial"):  # the first generation whose best-ever is the trial's best
        first = g.trial_evaluations[g.best_ever == g.best_ever.max()].min()
        assert ev[ev.trial == t].evaluations_to_best.iloc[0] == first
    assert "2 trials x 2 generations x population 6 = 24 fitness evaluations" in budget_line(cells)


def test_every_committed_cell_is_what_its_command_makes():
    """Each row of docs/results/families/cells.csv names the command that makes it: composing it (less the hydra
    keys, which shape no number) gives the run id the row's tables carry."""
    import pandas as pd

    from plasticrl.jobs.identity import run_id

    from .conftest import ROOT

    cells = pd.read_csv(ROOT / "docs" / "results" / "families" / "cells.csv")
    assert len(cells) >= 24 and set(cells["rule"]) == {"eq3", "abcd", "abcd_mod", "abcd_synapse"}
    wrong = [row.command for row in cells.itertuples()
             if run_id(compose_cfg(*[o for o in row.command.split()[1:] if not o.startswith("hydra.")])) != row.run]
    assert wrong == []
    assert (cells["evaluations"] == cells["evolution_trials"] * cells["generations"] * cells["population"]).all()
