"""docs/extending.md's examples, run: an optimiser from outside the package (examples/optimizers/).

The task family's example is tests/test_task_family.py; a gymnasium environment needs no code (tests/test_gym_task.py)."""

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from plasticrl.config import compose
from plasticrl.jobs import evolve as evolution
from plasticrl.jobs.experiment import prepare

from .conftest import plasticrl, resumed_and_whole

ROOT = Path(__file__).resolve().parent.parent
OPT_CONF = ROOT / "examples" / "optimizers" / "conf"
SMALL = ["task=mountain_car", "optimizer=hill_climber", "evolution.trials=2", "evolution.generations=4",
         "optimizer.population=6", "evaluation.trials=2", "evaluation.episodes=3", "evaluation.progress=false"]


@pytest.fixture(scope="module")
def hill_climber():
    sys.path.insert(0, str(OPT_CONF.parent))
    try:
        import hill_climber
    finally:
        sys.path.remove(str(OPT_CONF.parent))
    return hill_climber


def test_the_hill_climber_follows_its_docstring_by_hand(hill_climber):
    """One generation worked by hand with a twin generator: the parent beside parent + sigma N(0, 1), the best next."""
    opt = hill_climber.Optimizer(3, np.random.default_rng(5), population=4, sigma=0.5, init_range=[-2.0, 2.0])
    twin = np.random.default_rng(5)
    parent = twin.uniform(-2.0, 2.0, 3)
    np.testing.assert_array_equal(opt.parent, parent)
    seen = []
    f = opt.run_generation(lambda X: (seen.append(X.copy()), -np.sum(X ** 2, axis=1))[1])
    children = parent + 0.5 * twin.standard_normal((3, 3))
    np.testing.assert_array_equal(seen[0], np.vstack([parent, children]))
    i = int(np.argmax(f))
    np.testing.assert_array_equal(opt.parent, seen[0][i])
    assert (opt.generation, opt.evaluations, opt.best_f) == (1, 4, f[i])


def test_the_hill_climber_resumes_from_its_state_dict_and_climbs_a_sphere(hill_climber, tmp_path):
    sphere = lambda X: -np.sum((X - 0.3) ** 2, axis=1)  # noqa: E731
    make = lambda: hill_climber.Optimizer(4, np.random.default_rng(1), population=8, sigma=0.1)  # noqa: E731
    resumed, whole, _ = resumed_and_whole(make, sphere, total=60, cut=25, tmp_path=tmp_path)
    np.testing.assert_array_equal(resumed.best_x, whole.best_x)
    assert resumed.best_f == whole.best_f and resumed.evaluations == whole.evaluations == 60 * 8
    start = make()
    assert whole.best_f > sphere(start.parent[None])[0] and whole.best_f > -0.05  # it climbs towards 0.3


def test_the_cli_evolves_with_the_outside_optimizer(tmp_path):
    out = tmp_path / "run"
    res = plasticrl("--config-dir", str(OPT_CONF), *SMALL, f"hydra.run.dir={out}")
    assert res.returncode == 0, res.stderr
    evo = pd.read_parquet(out / "evolution.parquet")
    assert len(evo) == 8 and (evo["evaluations"] == 6).all()
    for _, trial in evo.groupby("trial"):
        np.testing.assert_array_equal(trial["best_ever"], np.maximum.accumulate(trial["best"]))
    rule = json.loads((out / "rule_final.json").read_text())
    assert rule["fitness"] == pytest.approx(evo["best_ever"].max())
    assert set(pd.read_parquet(out / "online.parquet")["agent"]) == {"rule_gen0", "rule_final"}


def test_a_run_with_the_outside_optimizer_killed_and_resumed_equals_the_whole(tmp_path, monkeypatch):
    cfg = compose(SMALL, config_dir=str(OPT_CONF))
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    prepare(cfg.copy()).run(whole)
    original, calls = evolution.Fitness.__call__, {"n": 0}

    def dying(self, X):
        calls["n"] += 1
        if calls["n"] == 6:  # in the second trial
            raise KeyboardInterrupt("killed")
        return original(self, X)

    monkeypatch.setattr(evolution.Fitness, "__call__", dying)
    with pytest.raises(KeyboardInterrupt):
        prepare(cfg.copy()).run(cut)
    monkeypatch.setattr(evolution.Fitness, "__call__", original)
    prepare(cfg.copy()).run(cut)
    for name in ("evolution.parquet", "online.parquet"):
        a, b = (pd.read_parquet(d / name) for d in (whole, cut))
        pd.testing.assert_frame_equal(a.drop(columns=[c for c in a if c == "wall_s"]),
                                      b.drop(columns=[c for c in b if c == "wall_s"]))


@pytest.mark.parametrize("override, message", [
    ("optimizer.module=no_such_optimizer", "optimizer.module: unknown optimizer 'no_such_optimizer'"),
    ("optimizer.module=json", "optimizer.module: module 'json' has no class Optimizer"),
    ("optimizer.sigma=-1", "optimizer.sigma: must be a number > 0, got -1"),
    ("+optimizer.momentum=0.9", "optimizer: hill_climber.Optimizer: "),
])
def test_a_bad_outside_optimizer_is_one_line_exit_2_nothing_written(override, message, tmp_path):
    out = tmp_path / "bad"
    res = plasticrl("--config-dir", str(OPT_CONF), *SMALL, override, f"hydra.run.dir={out}")
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and message in lines[0], res.stderr
    assert not out.exists()
