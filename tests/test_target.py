"""``evolution.target``: an evolutionary trial stops once its best fitness reaches the task's maximum (issue 20).

Checked against the same run without a target (identical up to the stop, the same final rule); the rows after the
stop carry no evaluations and run on flat. Resuming across a stopped trial: tests/test_evolution.py's kill/resume test.
"""

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

from plasticrl.jobs import evolve as evolution
from plasticrl.jobs.identity import run_id
from plasticrl.errors import ConfigError
from plasticrl.jobs.experiment import prepare

from .conftest import compose_cfg

# A cap of 40 steps: cart pole's best possible return is 40, which random rules reach within a few generations.
SMALL = ["task=cart_pole", "task.max_steps=40", "evolution.trials=3", "evolution.generations=5", "optimizer.population=12",
         "evaluation.trials=2", "evaluation.episodes=3", "evaluation.progress=false"]


def _evo(out):
    return pd.read_parquet(out / "evolution.parquet").drop(columns=["wall_s"])


def test_default_target_is_the_tasks_maximum():
    assert compose_cfg("task=cart_pole").evolution.target == 100000
    assert compose_cfg("task=cart_pole", "task.max_steps=2000").evolution.target == 2000
    for task in ("mountain_car", "acrobot", "ns_mountain_car", "mountain_car_vp"):
        assert compose_cfg(f"task={task}").evolution.target is None, task


def test_a_null_target_leaves_ids_and_checkpoints_as_they_were():
    cfg = compose_cfg("task=mountain_car")
    bare = cfg.copy()
    OmegaConf.set_struct(bare, False)
    del bare.evolution["target"]
    assert run_id(cfg) == run_id(bare)
    assert evolution.config_hash(cfg) == evolution.config_hash(bare)
    assert run_id(compose_cfg("task=mountain_car", "evolution.target=-110")) != run_id(cfg)
    # cart pole's max_return matters only as the target's default: without a target, the id of before
    pole = compose_cfg("task=cart_pole", "evolution.target=null")
    bare = pole.copy()
    OmegaConf.set_struct(bare, False)
    del bare.evolution["target"], bare.task["max_return"]
    assert run_id(pole) == run_id(bare) and evolution.config_hash(pole) == evolution.config_hash(bare)
    assert run_id(compose_cfg("task=cart_pole")) != run_id(pole)


@pytest.mark.parametrize("bad", ["abc", "nan", "inf", "[1,2]", "true"])
def test_a_bad_target_is_a_one_line_error(bad):
    with pytest.raises(ConfigError, match="evolution.target"):
        prepare(compose_cfg(*SMALL, f"evolution.target={bad}"))


@pytest.mark.parametrize("opt", ["cosyne", "cmaes", "openai_es"])  # one batch per generation
def test_a_trial_stops_at_the_target_and_equals_the_run_without_it_up_to_there(tmp_path, opt):
    with_t, without = tmp_path / "target", tmp_path / "none"
    prepare(compose_cfg(*SMALL, f"optimizer={opt}")).run(with_t)
    prepare(compose_cfg(*SMALL, f"optimizer={opt}", "evolution.target=null")).run(without)
    a, b = _evo(with_t), _evo(without)
    assert len(a) == len(b) == 15 and a["at_target"].any() and not b["at_target"].any()
    for trial, g in a.groupby("trial"):
        ref = b[b["trial"] == trial]
        hit = g.loc[g["at_target"], "generation"]
        if hit.empty:  # never reached: the same trial as without a target
            pd.testing.assert_frame_equal(g.drop(columns=["at_target", "run"]), ref.drop(columns=["at_target", "run"]))
            continue
        h = int(hit.min())
        assert (g["generation"] >= h).equals(g["at_target"])  # true from the hit on
        cols = ["best", "mean", "worst", "best_ever", "evaluations"]
        pd.testing.assert_frame_equal(g[g["generation"] <= h][cols].reset_index(drop=True),
                                      ref[ref["generation"] <= h][cols].reset_index(drop=True))
        after = g[g["generation"] > h]
        assert (after["evaluations"] == 0).all() and after["mean"].isna().all()
        assert (after["best"] == 40).all() and (after["best_ever"] == 40).all()
        assert ref["best_ever"].max() == 40  # nothing beats the cap, so stopping lost nothing
    # the hall of fame's first rule at the maximum is the one the run without a target keeps
    assert (with_t / "rule_final.json").read_text() == (without / "rule_final.json").read_text()


def test_cma_cosyne_stops_inside_the_generation(tmp_path):
    out = tmp_path / "run"
    prepare(compose_cfg(*SMALL, "optimizer.cma_iterations=4")).run(out)
    evo = _evo(out)
    hits = evo[evo["at_target"]].groupby("trial")["generation"].min()
    assert len(hits) >= 1
    per_gen = 12 * (1 + 4)
    for trial, h in hits.items():
        row = evo[(evo["trial"] == trial) & (evo["generation"] == h)].iloc[0]
        assert 0 < row["evaluations"] <= per_gen  # up to the batch that hit
        assert row["best_ever"] == 40
    assert (evo.loc[~evo["at_target"], "evaluations"] == per_gen).all()
    assert evo.loc[evo["at_target"], "evaluations"].sum() < per_gen * len(hits)  # some generation was cut short


def test_target_line_counts_trials_and_generations():
    evo = pd.DataFrame({"trial": [0, 0, 1, 1], "generation": [0, 1, 0, 1], "at_target": [False, True, False, False]})
    assert evolution.target_line(evo, 100000.0) == "training: 1/2 trials reached the target 100000 (at generation 1)"
    assert np.isnan(evolution._flat_rows(0, [3], 5.0)[0]["mean"])


def test_study_cells_count_trials_and_test_trials_at_the_target():
    from plasticrl.report.study import target_columns

    evo = pd.DataFrame({"trial": [0, 0, 1, 1, 2, 2], "generation": [0, 1, 0, 1, 0, 1],
                        "at_target": [False, True, True, True, False, False]})
    per_trial = pd.Series([40.0, 39.5, 40.0])
    assert target_columns(evo, per_trial, 40) == {"trials_at_target": 2, "target_generations": "1 0",
                                                  "test_trials_at_target": 2}
    assert target_columns(evo, per_trial, None)["trials_at_target"] is None
    assert target_columns(evo.drop(columns="at_target"), per_trial, 40)["test_trials_at_target"] is None
