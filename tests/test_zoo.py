"""Published rules (plasticrl.zoo): made from run folders by one command, listed, loaded by name or path."""

import json

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

import plasticrl
from plasticrl import zoo
from plasticrl.errors import ConfigError
from plasticrl.jobs.experiment import prepare

from .conftest import compose_cfg, plasticrl as cli

SMALL = ["task=mountain_car", "evolution.trials=2", "evolution.generations=2", "optimizer.population=8",
         "evaluation.trials=3", "evaluation.episodes=6", "evaluation.progress=false", "task.max_steps=120"]


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    """Two evolved runs as Hydra leaves them (config and overrides beside the tables)."""
    root = tmp_path_factory.mktemp("grid")
    for seed, extra in ((0, []), (1, ["optimizer.scheme=cosyne11", "evolution.select=validated",
                                      "evolution.validation.candidates=2", "evolution.validation.trials=2"])):
        overrides = [*SMALL, f"seed={seed}", *extra]
        out = root / "mountain_car" / f"s{seed}"
        cfg = compose_cfg(*overrides)
        prepare(cfg.copy()).run(out)
        (out / ".hydra").mkdir()
        OmegaConf.save(cfg, out / ".hydra" / "config.yaml")
        OmegaConf.save(OmegaConf.create(overrides), out / ".hydra" / "overrides.yaml")
    return root


def test_publish_writes_each_evolved_run_with_its_provenance_and_a_rerun_writes_the_same(grid, tmp_path):
    into = tmp_path / "zoo"
    written = zoo.publish(grid, into)
    assert sorted(p.relative_to(into).as_posix() for p in written) == [
        "mountain_car/default.validated.cosyne11/s1.json", "mountain_car/default/s0.json"]
    meta = json.loads((into / "mountain_car" / "default" / "s0.json").read_text())
    final = json.loads((grid / "mountain_car" / "s0" / "rule_final.json").read_text())
    assert meta["weights"] == final["weights"] and meta["fitness"] == final["fitness"]
    assert meta["protocol"] == "best_ever, jmlr" and meta["reading"] == "default" and meta["seed"] == 0
    assert meta["evolutionary_trial"] == final["evolutionary_trial"] and "generation" in meta
    online = pd.read_parquet(grid / "mountain_car" / "s0" / "online.parquet")
    rows = online[online["agent"] == "rule_final"]
    per_trial = rows[rows["episode"] >= 6 - 6].groupby("trial")["return"].mean()  # 6 episodes: Table 2's window clipped
    assert meta["test_mean"] == pytest.approx(per_trial.mean()) and meta["test_median"] == pytest.approx(per_trial.median())
    assert meta["command"].startswith("plasticrl task=mountain_car") and "seed=0" in meta["command"]
    other = json.loads((into / "mountain_car" / "default.validated.cosyne11" / "s1.json").read_text())
    assert other["protocol"] == "validated, cosyne11" and other["scheme"] == "cosyne11"
    before = {p: p.read_bytes() for p in written}
    zoo.publish(grid, into)
    assert all(p.read_bytes() == b for p, b in before.items())
    table = zoo.listing(into)
    assert list(table["name"]) == ["zoo:mountain_car/default.validated.cosyne11/s1", "zoo:mountain_car/default/s0"]


def test_a_name_not_published_is_one_line_and_no_name_leaves_the_zoo(grid, tmp_path):
    with pytest.raises(ConfigError, match=r"^rule: no published rule zoo:mountain_car/default/s99; published: "):
        plasticrl.load_rule("zoo:mountain_car/default/s99")
    (tmp_path / "secret.json").write_text(json.dumps({"form": 3, "weights": [0.0] * 6}))
    zoo.publish(grid, tmp_path / "zoo")
    for name in ("zoo:../secret", "zoo:mountain_car/../../secret/s0", "zoo:/etc/passwd"):
        with pytest.raises(ConfigError, match=r"no published rule"):
            zoo.path_of(name, tmp_path / "zoo", key="rule")


def test_load_rule_by_name_or_path():
    published = zoo.names()
    if not published:
        pytest.skip("no rule published in this checkout")
    name = "zoo:" + published[0]
    w = plasticrl.load_rule(name)
    assert np.array_equal(w, plasticrl.load_rule(str(zoo.path_of(name))))
    assert w.shape == (len(zoo.metadata(name)["names"]),)


def test_a_published_name_on_the_command_line(tmp_path, cli_env):
    bad = cli("agent=rule", "agent.weights=zoo:nowhere/default/s0", f"hydra.run.dir={tmp_path / 'r'}", env=cli_env)
    lines = bad.stderr.strip().splitlines()
    assert bad.returncode == 2 and len(lines) == 1 and lines[0].startswith(
        "plasticrl: error: agent.weights: no published rule zoo:nowhere/default/s0; published:"), bad.stderr
    assert not (tmp_path / "r").exists()


def test_the_mountain_car_default_seed_0_rule_reproduces_its_table2_seeds_value():
    """The published rule of the committed reproduction's mountain car default cell, tested as Table 2 tests it
    (30 trials x 1000 episodes, the last 200), equals that cell's table2_seeds.csv value exactly."""
    name = "zoo:mountain_car/default/s0"
    if "mountain_car/default/s0" not in zoo.names():
        pytest.skip("not published in this checkout")
    from .conftest import ROOT

    seeds = pd.read_csv(ROOT / "docs" / "results" / "reproduce" / "paper" / "table2_seeds.csv")
    want = seeds[(seeds["task"] == "mountain_car") & (seeds["agent"] == "rule_final") & (seeds["reading"] == "default")
                 & (seeds["seed"] == 0)]["value"].item()
    import math

    from plasticrl.analysis.stats import per_trial_means

    df = plasticrl.test_rule(plasticrl.load_rule(name), "mountain_car", trials=30, episodes=1000, progress=False)
    per_trial = per_trial_means(df)["mean_return"].to_numpy()
    # Table 2's value: the mean of the 30 per-trial means, their sum exactly rounded (pandas' grouped mean, which
    # table2_seeds.csv used, compensates its sum; a plain one can differ in the last bit)
    got = math.fsum(per_trial) / len(per_trial)
    assert len(per_trial) == 30 and got == want
    assert zoo.metadata(name)["test_mean"] == want
