"""Transfer matrix and multi-task rules: the normalisation, the matrix, both experiments end to end, bad input."""

import json

import numpy as np
import pandas as pd
import pytest

from plasticrl.jobs.common import rule_settings
from plasticrl.jobs.transfer import MATRIX_COLUMNS, matrix, task_setups, test_on_tasks
from plasticrl.config import compose
from plasticrl.errors import ConfigError
from plasticrl.jobs.experiment import prepare
from plasticrl.analysis.scale import bounds, denormalise, normalise
from plasticrl.analysis.paper import TABLE4
from plasticrl.report.general import comparison, pivot

from .conftest import plasticrl

QUIET = ["evaluation.progress=false"]
TINY_TEST = ["evaluation.trials=2", "evaluation.episodes=3", *QUIET]
TINY_TRAIN = ["evolution.trials=1", "evolution.generations=2", "optimizer.population=8", "general.train_max_steps=500",
              "general.test_max_steps=500"]


# --------------------------------------------------------------------------- normalisation, by hand


@pytest.mark.parametrize("task, value, max_steps, expected", [
    ("mountain_car", -158.0, None, 0.0),                     # floor: Table 2 Gen 0
    ("mountain_car", -101.0, None, 1.0),                     # ceiling: Table 1's optimum
    ("mountain_car", -129.5, None, 0.5),
    ("mountain_car", -1000.0, None, -842.0 / 57.0),          # (-1000 + 158) / (-101 + 158)
    ("acrobot", -74.0, None, 105.9 / 112.1),                 # (-74 + 179.9) / (-67.8 + 179.9)
    ("acrobot", -67.8, None, 1.0),                           # SARSA (full), the row's best
    ("cart_pole", 457.4, None, 0.0),
    ("cart_pole", 100_000.0, None, 1.0),
    ("cart_pole", 50_228.7, None, 0.5),                      # 457.4 + 0.5 * (100000 - 457.4)
    ("cart_pole", 2000.0, 2000, 1.0),                        # capped: the cap is the ceiling
    ("cart_pole", 1228.7, 2000, 0.5),                        # (1228.7 - 457.4) / (2000 - 457.4)
    ("cart_pole", 2000.0, 200_000, (2000 - 457.4) / (100_000 - 457.4)),  # a cap above 100k: still 100k
    ("ns_mountain_car", -219.8, None, 1.0),                  # Rule (Gen 100), the row's best
    ("ns_mountain_car", -475.0, None, 0.5),                  # (-475 + 730.2) / (-219.8 + 730.2)
])
def test_normalise_by_hand(task, value, max_steps, expected):
    assert normalise(task, value, max_steps) == pytest.approx(expected, abs=1e-12)
    assert denormalise(task, expected, max_steps) == pytest.approx(value, abs=1e-9)


def test_normalise_arrays_and_bad_tasks():
    np.testing.assert_allclose(normalise("mountain_car", np.array([-158.0, -101.0])), [0.0, 1.0])
    assert bounds("acrobot") == (-179.9, -67.8)
    with pytest.raises(ConfigError, match="mountain_car_vp"):
        normalise("mountain_car_vp", -100.0)
    with pytest.raises(ConfigError, match="^general.train_max_steps: cart_pole's step cap 400 leaves no scale"):
        bounds("cart_pole", 400, key="general.train_max_steps")


# --------------------------------------------------------------------------- the matrix


def test_matrix_shape_labels_and_test_lengths():
    cfg = compose(["+experiment=transfer", *TINY_TEST])
    rule = rule_settings(cfg)
    names = ["acrobot", "mountain_car"]
    setups = task_setups(cfg, names, rule, "transfer.test_max_steps")
    rules = {"mountain_car": np.asarray(TABLE4["mountain_car"]), "acrobot": np.asarray(TABLE4["acrobot"]), "mine": np.zeros(6)}
    online = test_on_tasks(rules, setups)
    assert len(online) == 3 * 2 * 2 * 3  # rules x tasks x trials x episodes
    df = matrix(online, setups, {k: "table4" if k != "mine" else "zeros" for k in rules})
    assert list(df.columns) == list(MATRIX_COLUMNS) and len(df) == 6
    assert set(zip(df["rule_task"], df["test_task"])) == {(r, t) for r in rules for t in names}
    for r in df.itertuples():  # the cell's normalised value is its mean return on the task's scale
        assert r.normalised == pytest.approx(normalise(r.test_task, r.mean_return))
        here = online[(online["agent"] == r.rule_task) & (online["task"] == r.test_task)]
        assert r.mean_return == pytest.approx(here.groupby("trial")["return"].mean().mean())
    p = pivot(df)
    assert p.shape == (3, 2)
    assert list(p.columns) == ["mountain_car", "acrobot"]  # the paper's order, whatever the config's
    assert list(p.index) == ["mountain_car", "acrobot", "mine"]  # task-specific rules first, then the others


def test_each_task_keeps_its_own_test_length_unless_set():
    rule = rule_settings(compose([]))
    own = task_setups(compose(["+experiment=transfer"]), ["mountain_car", "ns_mountain_car", "cart_pole"], rule, "transfer.test_max_steps")
    assert [(s.spec.episodes, s.spec.last) for s in own.values()] == [(1000, 200), (3000, 500), (1000, 200)]
    assert own["cart_pole"].task.max_steps == 100_000
    cfg = compose(["+experiment=transfer", "evaluation.episodes=300", "transfer.test_max_steps=2000"])
    given = task_setups(cfg, ["mountain_car", "ns_mountain_car", "cart_pole"], rule, "transfer.test_max_steps")
    assert [(s.spec.episodes, s.spec.last) for s in given.values()] == [(300, 200), (300, 300), (300, 200)]
    assert [s.task.max_steps for s in given.values()] == [1000, 1000, 2000]  # the cap shortens cart pole only


def test_comparison_within_and_above_gen0():
    general = pd.DataFrame({"rule_task": ["general_final", "general_final"], "test_task": ["acrobot", "mountain_car"],
                            "mean_return": [-80.0, -170.0], "normalised": [normalise("acrobot", -80.0), normalise("mountain_car", -170.0)],
                            "trained": [True, False]})
    compare = pd.DataFrame({"rule_task": ["acrobot", "mountain_car"], "test_task": ["acrobot", "mountain_car"],
                            "mean_return": [-74.0, -104.0], "normalised": [normalise("acrobot", -74.0), normalise("mountain_car", -104.0)],
                            "rule_source": ["x", "y"]})
    comp = comparison(general, compare).set_index("task")
    assert comp.loc["acrobot", "gap"] == pytest.approx(6.0 / 112.1) and comp.loc["acrobot", "within"]
    assert not comp.loc["mountain_car", "within"] and not comp.loc["mountain_car", "above_gen0"]
    assert list(comp.index) == ["mountain_car", "acrobot"]


# --------------------------------------------------------------------------- end to end through the CLI


@pytest.fixture(scope="module")
def transfer_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("transfer") / "run"
    res = plasticrl("+experiment=transfer", "transfer.missing=table4", "transfer.rules_dir=/nowhere", "transfer.test_max_steps=500",
                    *TINY_TEST, f"hydra.run.dir={out}")
    assert res.returncode == 0, res.stderr[-3000:]
    return out, res


def test_transfer_end_to_end(transfer_run):
    out, res = transfer_run
    df = pd.read_parquet(out / "transfer.parquet")
    tasks = ["mountain_car", "acrobot", "cart_pole", "ns_mountain_car"]
    assert list(df.columns) == list(MATRIX_COLUMNS) and len(df) == 16
    assert set(zip(df["rule_task"], df["test_task"])) == {(r, t) for r in tasks for t in tasks}
    assert set(df["rule_source"]) == {"table4"} and set(df["trials"]) == {2} and set(df["episodes"]) == {3}
    assert df.loc[df["test_task"] == "cart_pole", "ceiling"].eq(500).all()
    online = pd.read_parquet(out / "transfer_online.parquet")
    assert len(online) == 16 * 2 * 3
    report = (out / "report.md").read_text()
    assert "## Transfer matrix" in report and "![Transfer matrix](transfer.png)" in report and (out / "transfer.png").stat().st_size > 0
    assert "rule mountain_car (table4) on acrobot: mean return over the last 3 episodes" in res.stdout


def test_general_end_to_end_holdout_resume_and_report(transfer_run, tmp_path):
    compare = transfer_run[0] / "transfer.parquet"
    out = tmp_path / "general"
    args = ["+experiment=general", *TINY_TRAIN, *TINY_TEST, "general.holdout=ns_mountain_car", f"general.compare={compare}",
            f"hydra.run.dir={out}"]
    res = plasticrl(*args)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "training on mountain_car, acrobot, cart_pole:" in res.stdout
    online = pd.read_parquet(out / "online.parquet")
    assert list(online.columns) == ["agent", "task", "trial", "episode", "return", "steps", "seed", "run"]
    assert set(online["agent"]) == {"general_gen0", "general_final"}
    assert set(online["task"]) == {"mountain_car", "acrobot", "cart_pole", "ns_mountain_car"}  # one test run per task
    assert online["run"].nunique() == 1 and set(online["seed"]) == {0}
    g = pd.read_parquet(out / "general.parquet")
    assert len(g) == 8 and g.loc[g["holdout"], "test_task"].unique().tolist() == ["ns_mountain_car"]
    assert not g.loc[g["test_task"] == "ns_mountain_car", "trained"].any() and g.loc[g["test_task"] != "ns_mountain_car", "trained"].all()
    evo = pd.read_parquet(out / "evolution.parquet")
    assert len(evo) == 2 and {"norm_mountain_car", "norm_acrobot", "norm_cart_pole"} <= set(evo.columns)
    assert "norm_ns_mountain_car" not in evo.columns  # held out: not trained on
    # the fitness is the mean over the training tasks of the normalised fitness
    np.testing.assert_allclose(evo[["norm_mountain_car", "norm_acrobot", "norm_cart_pole"]].mean(axis=1), evo["best"])
    rule = json.loads((out / "rule_final.json").read_text())
    assert rule["tasks"] == ["mountain_car", "acrobot", "cart_pole"] and rule["holdout"] == "ns_mountain_car"
    assert rule["fitness"] == pytest.approx(evo["best_ever"].max())
    report = (out / "report.md").read_text()
    assert "## Leave-one-out" in report and "NS Mountain Car** (held out)" in report and "task-specific rule" in report
    assert (out / "general.png").exists()
    # rerun in the same folder: resumes from the checkpoint (nothing left to train), same tables
    again = plasticrl(*args)
    assert again.returncode == 0, again.stderr[-3000:]
    assert "resumed: nothing left to train" in again.stdout
    pd.testing.assert_frame_equal(pd.read_parquet(out / "online.parquet"), online)
    # other training settings in the same folder: refused on one line
    other = plasticrl(*args, "general.fitness_floor=-1")
    assert other.returncode == 2 and other.stderr.strip().splitlines() == [
        f"plasticrl: error: hydra.run.dir: {out} holds a checkpoint of a run with other settings; choose another run directory"]


@pytest.mark.parametrize("args, message", [
    (["+experiment=general", "general.holdout=pong"], "general.holdout: must be null or one of general.tasks"),
    (["+experiment=transfer"], "transfer.rules.mountain_car: no rule file at 'outputs/reproduce/paper/mountain_car/evolve/rule_final.json'"),
])
def test_bad_config_one_line_exit_2_nothing_written(args, message, tmp_path):
    out = tmp_path / "run"
    res = plasticrl(*args, f"hydra.run.dir={out}", cwd=tmp_path)  # not this checkout, whose outputs/ may hold rules
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"plasticrl: error: {message}"), lines
    assert not out.exists()


@pytest.mark.parametrize("overrides, message", [
    (["+experiment=general", "general.tasks=[acrobot,mountain_car_vp]"], "general.tasks: unknown task 'mountain_car_vp'; allowed:"),
    (["+experiment=general", "general.tasks=[acrobot,acrobot]"], "general.tasks: lists a task twice"),
    (["+experiment=general", "general.tasks=[acrobot]", "general.holdout=acrobot"], "general.holdout: leaves no task to train on"),
    (["+experiment=general", "general.train_max_steps=300"], "general.train_max_steps: cart_pole's step cap 300 leaves no scale"),
    (["+experiment=general", "general.test_max_steps=0"], "general.test_max_steps: must be an integer >= 1, got 0"),
    (["+experiment=general", "general.fitness.acrobot.last=30"], "general.fitness.acrobot.last: must be <= the fitness episodes (10), got 30"),
    (["+experiment=general", "general.fitness.ns_mountain_car.trials=0"], "general.fitness.ns_mountain_car.trials: must be an integer >= 1"),
    (["+experiment=general", "general.fitness_floor=low"], "general.fitness_floor: must be null or a number"),
    (["+experiment=general", "general.compare=/nowhere/transfer.parquet"], "general.compare: no transfer table at"),
    (["+experiment=general", "evolution.generations=0"], "evolution.generations: must be an integer >= 1"),
    (["+experiment=general", "evaluation.episodes=-5"], "evaluation.episodes: must be an integer >= 1, got -5"),
    (["+experiment=general", "optimizer.population=2"], "optimizer.population"),
    (["+experiment=transfer", "transfer.missing=maybe"], "transfer.missing: must be one of ['error', 'table4']"),
    (["+experiment=transfer", "transfer.missing=table4", "transfer.tasks=[]"], "transfer.tasks: must be a non-empty list"),
    (["+experiment=transfer", "transfer.missing=table4", "+transfer.extra.mine=/nowhere.json"], "transfer.extra.mine: no rule file at"),
    (["+experiment=transfer", "transfer.missing=table4", "+transfer.extra.acrobot=/nowhere.json"], "transfer.extra.acrobot: label 'acrobot' is already a row"),
    (["+experiment=transfer", "transfer.missing=table4", "rule=eq2"], "rule: the paper's Table 4 rules are Eq. 3 rules"),
])
def test_bad_settings_name_the_key(overrides, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # transfer's default rule files are relative: not this checkout's outputs/
    with pytest.raises(ConfigError) as err:
        prepare(compose(overrides))
    assert str(err.value).startswith(message), str(err.value)
    assert "\n" not in str(err.value)
