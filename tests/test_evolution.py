"""The training phase in process: resume after a kill equals an uninterrupted run; local equals Ray."""

import json

import numpy as np
import pandas as pd
import pytest

from plasticrl.analysis import paper
from plasticrl.jobs import evolve as evolution
from plasticrl.jobs.common import TestSpec, run_test_phase
from plasticrl.jobs.evolve import LocalBackend
from plasticrl.jobs.experiment import prepare
from plasticrl.engine.simulate import Simulator

from .conftest import compose_cfg, make_task

SMALL = ["evolution.trials=2", "evolution.generations=4", "optimizer.population=8",
         "evaluation.trials=2", "evaluation.episodes=3", "evaluation.progress=false"]


def _tables(out):
    evo = pd.read_parquet(out / "evolution.parquet").drop(columns=["wall_s"])
    tables = [evo, pd.read_parquet(out / "online.parquet"), (out / "rule_final.json").read_text()]
    if (out / "validation.parquet").exists():
        tables.append(pd.read_parquet(out / "validation.parquet").drop(columns=["wall_s"]))
    return tables


POLE = ["optimizer.cma_iterations=2"]


@pytest.mark.parametrize("task, opt, extra", [
    ("acrobot", "cosyne", []), ("cart_pole", "cma_cosyne", ["task.max_steps=300", *POLE]), ("mountain_car", "cmaes", []),
    ("acrobot", "openai_es", []),
    ("cart_pole", "cma_cosyne", ["task.max_steps=40", "evolution.trials=3", *POLE]),  # trials stop at evolution.target
    ("mountain_car", "cmaes", ["rule=abcd_synapse", "task.max_steps=100"]),  # a 75-weight genome (5 per synapse)
    # the released CoSyNe and the validated final rule, resumed across a validated trial
    ("acrobot", "cosyne", ["optimizer.scheme=cosyne11", "optimizer.stagnation=2", "evolution.select=validated",
                           "evolution.validation.candidates=3", "evolution.validation.trials=2"]),
    ("cart_pole", "cma_cosyne", ["task.max_steps=300", *POLE, "optimizer.scheme=cosyne11", "evolution.select=validated",
                                 "evolution.validation.mode=expected", "evolution.validation.candidates=2"]),
])
def test_resume_after_kill_equals_uninterrupted(tmp_path, monkeypatch, task, opt, extra):
    cfg = compose_cfg(f"task={task}", f"optimizer={opt}", *SMALL, *extra)
    whole = tmp_path / "whole"
    prepare(cfg.copy()).run(whole)
    if "task.max_steps=40" in extra:  # the case is there to resume across a stopped trial
        assert pd.read_parquet(whole / "evolution.parquet")["at_target"].any()

    calls = {"n": 0}
    original = evolution.Fitness.__call__

    def dying(self, X):
        calls["n"] += 1
        if calls["n"] == 6:
            raise KeyboardInterrupt("killed")
        return original(self, X)

    cut = tmp_path / "cut"
    monkeypatch.setattr(evolution.Fitness, "__call__", dying)
    with pytest.raises(KeyboardInterrupt):
        prepare(cfg.copy()).run(cut)
    assert (cut / "checkpoint.npz").exists() and not (cut / "evolution.parquet").exists()
    monkeypatch.setattr(evolution.Fitness, "__call__", original)
    prepare(cfg.copy()).run(cut)
    for a, b in zip(_tables(whole), _tables(cut)):
        if isinstance(a, pd.DataFrame):
            pd.testing.assert_frame_equal(a, b)
        else:
            assert a == b


def test_checkpoint_key_ignores_what_does_not_shape_training():
    base = evolution.config_hash(compose_cfg("task=ns_mountain_car"))
    for same in ("sarsa.full.alpha=0.3", "evaluation.trials=5", "evaluation.episodes=7", "reproduction.parts=[evolve]",
                 "threads=1", "evaluation.progress=false", "reproduction.quick.generations=3", "agent=sarsa"):
        assert evolution.config_hash(compose_cfg("task=ns_mountain_car", same)) == base, same
    for other in ("task.fitness.episodes=20", "task.physics.force=0.002", "optimizer.population=40", "seed=1",
                  "evolution.generations=50", "rule=eq2"):
        assert evolution.config_hash(compose_cfg("task=ns_mountain_car", other)) != base, other


def test_a_checkpoint_of_other_settings_is_refused(tmp_path):
    out = tmp_path / "run"
    cfg = compose_cfg("task=mountain_car", *SMALL)
    prepare(cfg).run(out)
    (out / "evolution.parquet").unlink()  # as if killed: only the checkpoint remains
    with pytest.raises(Exception, match="checkpoint"):
        prepare(compose_cfg("task=mountain_car", *SMALL, "task.fitness.last=2")).run(out)


def test_training_made_on_another_task_is_refused_though_the_config_is_the_same(tmp_path):
    """Session 13's bug, in its shape: a job whose task was built otherwise than its config says (the profile's
    cart pole with 2 actions under a config of 3). Its finished cell and its checkpoint are refused by the job
    that builds the task right, naming the folder, and nothing there is overwritten; the same task, and a
    checkpoint from before the task was recorded, resume to the same tables."""
    from omegaconf import OmegaConf

    from plasticrl.kernels.envs import build_task
    from plasticrl.errors import ConfigError
    from plasticrl.runtime.io import load_checkpoint, save_checkpoint

    cfg = compose_cfg("task=cart_pole", *SMALL, "task.max_steps=60", *POLE)
    two = build_task(cfg.task, "partial")
    three = build_task(OmegaConf.merge(cfg.task, {"physics": {"n_actions": 3}}), "partial")
    assert evolution.task_fingerprint(two) != evolution.task_fingerprint(three)
    assert evolution.task_fingerprint(two) == evolution.task_fingerprint(build_task(cfg.task, "partial"))
    out = tmp_path / "run"
    evolution.prepare(cfg, two).run(out)
    evo, online, rule = _tables(out)
    files = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(ConfigError, match=r"^hydra.run.dir: .*run holds a checkpoint of training on another task"):
        evolution.prepare(cfg, three).run(out)  # a finished cell
    (out / "online.parquet").unlink()  # as if killed before testing: the checkpoint is what is left
    with pytest.raises(ConfigError, match="another task"):
        evolution.prepare(cfg, three).run(out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == {k: v for k, v in files.items() if k != "online.parquet"}

    state = load_checkpoint(out / evolution.CHECKPOINT, "evolution")
    assert state.pop("task") == evolution.task_fingerprint(two)
    save_checkpoint(out / evolution.CHECKPOINT, state, "evolution")  # a checkpoint written before the entry
    evolution.prepare(cfg, two).run(out)
    evo2, online2, rule2 = _tables(out)
    pd.testing.assert_frame_equal(evo, evo2)
    pd.testing.assert_frame_equal(online, online2)
    assert rule == rule2


def test_best_ever_is_monotone_and_fitness_follows_section_3_5(tmp_path):
    cfg = compose_cfg("task=mountain_car", *SMALL)
    out = tmp_path / "run"
    prepare(cfg).run(out)
    evo = pd.read_parquet(out / "evolution.parquet")
    for _, g in evo.groupby("trial"):
        assert np.all(np.diff(g["best_ever"].to_numpy()) >= 0)
        assert np.all(g["best_ever"].to_numpy() >= g["best"].to_numpy())
    # fitness = mean of the last 3 of 10 episodes of one trial (Section 3.5)
    sim = Simulator(make_task("mountain_car"))
    fit = evolution.Fitness(LocalBackend(sim), 1, 10, 3, seed=0, trial=0)
    X = np.random.default_rng(0).uniform(-1, 1, (4, 6))
    f = fit(X)
    seed = int(evolution.stream_seed(np.uint64(0), 1_000_003, 0))
    R = sim.run(X, 1, 10, seed).returns
    np.testing.assert_array_equal(f, R[:, 0, -3:].mean(axis=1))


def test_ray_backend_equals_local():
    pytest.importorskip("ray")
    import ray

    sim = Simulator(make_task("acrobot"))
    X = np.random.default_rng(1).uniform(-1, 1, (7, 6))
    cfg = compose_cfg("evaluation.backend=ray", "ray.chunks=3")
    try:
        ray_backend = evolution.make_backend(cfg, sim)
        got = ray_backend(X, 2, 3, 99)
        got_expected = ray_backend.expected(X, 3, 99, 64, 2)
    finally:
        ray.shutdown()
    local = LocalBackend(sim)
    for a, b in zip(got, local(X, 2, 3, 99)):  # returns, and each rule's distinct branches
        np.testing.assert_array_equal(a, b)
    for a, b in zip(got_expected, local.expected(X, 3, 99, 64, 2)):  # expected returns, leaves, capped
        np.testing.assert_array_equal(a, b)


def test_test_phase_resumes_from_saved_chunks(tmp_path, monkeypatch):
    sim = Simulator(make_task("acrobot"))
    w = np.array(paper.TABLE4["acrobot"])
    spec = TestSpec(trials=5, episodes=3, last=3, seed=4, progress=False)
    whole = run_test_phase(sim, w, spec, "rule_paper", chunk=2)
    calls = {"n": 0}
    original = Simulator.run

    def dying(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Simulator, "run", dying)
    with pytest.raises(KeyboardInterrupt):
        run_test_phase(sim, w, spec, "rule_paper", chunk=2, scratch=tmp_path)
    assert len(list(tmp_path.glob("*.parquet"))) == 2
    calls["n"] = -100
    resumed = run_test_phase(sim, w, spec, "rule_paper", chunk=2, scratch=tmp_path)
    assert calls["n"] == -99  # only the missing chunk was simulated
    pd.testing.assert_frame_equal(whole, resumed)


VALIDATED = ["task=mountain_car", *SMALL, "task.max_steps=200", "evolution.select=validated",
             "evolution.validation.candidates=3", "evolution.validation.trials=2", "evolution.validation.episodes=5"]


def test_validated_selection_keeps_k_distinct_candidates_a_trial_and_the_best_validated_is_final(tmp_path):
    cfg = compose_cfg(*VALIDATED)
    out = tmp_path / "run"
    prepare(cfg.copy()).run(out)
    val = pd.read_parquet(out / "validation.parquet")
    evo = pd.read_parquet(out / "evolution.parquet")
    assert list(val.groupby("trial").size()) == [3, 3] and val["chosen"].sum() == 1
    # each trial's candidates are its best distinct training fitnesses: the best equals the trial's best_ever
    for k, rows in val.groupby("trial"):
        assert rows["fitness"].max() == evo[evo["trial"] == k]["best_ever"].max()
        assert (rows["val_min"] <= rows["val_median"]).all() and (rows["val_min"] <= rows["val_mean"]).all()
    chosen = val[val["chosen"]].iloc[0]
    assert chosen["val_mean"] == val["val_mean"].max()
    final = json.loads((out / "rule_final.json").read_text())
    assert final["evolutionary_trial"] == chosen["trial"] and final["generation"] == chosen["generation"]
    assert final["selection"] == "validated" and final["validation_mean"] == chosen["val_mean"]
    # the chosen rule re-run on the validation's streams by another path (the scalar kernel, no memo) gives its mean
    task = make_task("mountain_car", "partial", "task.max_steps=200")
    sim = Simulator(task, evolution.rule_settings(cfg), memo=False, kernel="scalar")
    vseed = int(evolution.stream_seed(np.uint64(0), evolution.VALIDATION_STREAM, 0))
    R = sim.run(np.asarray(final["weights"])[None, :], 2, 5, vseed).returns[0, :, -3:].mean(axis=1)
    assert np.isclose(R.mean(), chosen["val_mean"], rtol=0, atol=1e-12)
    # the streams are not the test's (seed 0) nor training's
    assert vseed not in (0, int(evolution.stream_seed(np.uint64(0), 1_000_003, 0)))


def test_best_ever_ignores_the_validation_keys_and_keeps_its_run_id():
    from plasticrl.jobs.identity import run_id

    base = compose_cfg("task=mountain_car")
    other = compose_cfg("task=mountain_car", "evolution.validation.trials=7", "optimizer.stagnation=5")
    assert run_id(base) == run_id(other) and evolution.config_hash(base) == evolution.config_hash(other)
    assert run_id(base) != run_id(compose_cfg("task=mountain_car", "evolution.select=validated"))
    assert run_id(base) != run_id(compose_cfg("task=mountain_car", "optimizer.scheme=cosyne11"))


def test_validated_selection_gives_the_same_tables_whatever_the_threads_or_the_memo(tmp_path):
    import numba

    runs = []
    for threads, memo in ((1, "true"), (2, "false")):
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        try:
            cfg = compose_cfg(*VALIDATED, "optimizer.scheme=cosyne11", f"evaluation.memo={memo}")
            out = tmp_path / f"t{threads}"
            prepare(cfg.copy()).run(out)
            runs.append(out)
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    a, b = _tables(runs[0]), _tables(runs[1])
    assert len(a) == 4  # evolution, online, rule_final.json, validation
    for x, y in zip(a, b):
        if isinstance(x, pd.DataFrame):
            pd.testing.assert_frame_equal(x.drop(columns=["run"], errors="ignore"), y.drop(columns=["run"], errors="ignore"))
        else:
            assert x == y
