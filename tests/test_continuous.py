"""Continuous control (issue 35): the continuous classics and MuJoCo through gymnasium (the ``mujoco`` extra), and
``task.variant``, a body the rule never trained on. An env whose extra is not installed is skipped; the one-line error
without it is tested either way."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from plasticrl.api import compose_job  # noqa: E402
from plasticrl.errors import ConfigError  # noqa: E402
from plasticrl.jobs.common import make_simulator  # noqa: E402
from plasticrl.jobs.experiment import make_any_task, prepare  # noqa: E402

try:
    import mujoco  # noqa: F401

    HAVE_MUJOCO = True
except ImportError:
    HAVE_MUJOCO = False
needs_mujoco = pytest.mark.skipif(not HAVE_MUJOCO, reason="pip install 'plasticrl[mujoco]'")


def task_of(*overrides):
    cfg = compose_job(["task=gym", *overrides])
    return cfg, make_any_task(cfg)


def test_a_mujoco_id_without_the_extra_says_what_to_install(monkeypatch):
    import builtins

    real = builtins.__import__

    def no_mujoco(name, *args, **kw):
        if name == "mujoco" or name.startswith("mujoco."):
            raise ImportError("No module named 'mujoco'")
        return real(name, *args, **kw)

    monkeypatch.setattr(builtins, "__import__", no_mujoco)
    with pytest.raises(ConfigError) as err:
        task_of("task.id=Hopper-v5")
    msg = str(err.value)
    assert msg.startswith("task.id:") and "pip install 'plasticrl[mujoco]'" in msg and "\n" not in msg


@pytest.mark.parametrize("env_id", ["HalfCheetah-v5", "Hopper-v5", "Ant-v5", "Pendulum-v1", "MountainCarContinuous-v0",
                                    "LunarLanderContinuous-v3", "BipedalWalker-v3"])
def test_continuous_envs_run_on_a_deep_plastic_policy(env_id):
    try:
        gymnasium.make(env_id).close()
    except gymnasium.error.DependencyNotInstalled as err:
        pytest.skip(str(err).splitlines()[0])
    cfg, task = task_of(f"task.id={env_id}", "task.max_steps=20", "policy.hidden=[8]", "policy.init=normal", "task.clip=10")
    sim = make_simulator(cfg, task)
    assert task.box and task.n_actions == gymnasium.make(env_id).action_space.shape[0]
    w = np.random.default_rng(0).normal(0.0, 0.1, (2, sim.n_weights))
    ro = sim.run(w, 1, 2, seed=0)
    assert np.all(np.isfinite(ro.returns)) and ro.steps.min() >= 1 and np.all(np.isfinite(ro.final_weights))


@needs_mujoco
def test_a_variant_changes_the_body_and_the_default_does_not():
    _, plain = task_of("task.id=HalfCheetah-v5")
    _, heavy = task_of("task.id=HalfCheetah-v5", "task.variant={body_mass: {torso: 2.0}, actuator_gear: {bthigh: 0.0}}")
    ref = gymnasium.make("HalfCheetah-v5").unwrapped.model
    m0, m1 = plain.make_env().unwrapped.model, heavy.make_env().unwrapped.model
    torso, bthigh = ref.body("torso").id, ref.actuator("bthigh").id
    np.testing.assert_array_equal(m0.body_mass, ref.body_mass)
    np.testing.assert_array_equal(m0.actuator_gear, ref.actuator_gear)
    assert m1.body_mass[torso] == 2.0 * ref.body_mass[torso]
    np.testing.assert_array_equal(m1.body_inertia[torso], 2.0 * ref.body_inertia[torso])
    assert m1.actuator_gear[bthigh, 0] == 0.0 and m1.actuator_gear[bthigh + 1, 0] == ref.actuator_gear[bthigh + 1, 0]
    others = [i for i in range(ref.nbody) if i != torso]
    np.testing.assert_array_equal(m1.body_mass[others], ref.body_mass[others])
    # the same actions move the two bodies differently
    e0, e1 = plain.make_env(), heavy.make_env()
    o0, _ = e0.reset(seed=1)
    o1, _ = e1.reset(seed=1)
    np.testing.assert_array_equal(o0, o1)
    a = np.full(6, 0.5)
    for _ in range(20):
        o0 = e0.step(a)[0]
        o1 = e1.step(a)[0]
    assert np.abs(o0 - o1).max() > 1e-3


@needs_mujoco
@pytest.mark.parametrize("variant,key", [
    ("{body_mass: {tail: 2.0}}", "task.variant.body_mass.tail"),
    ("{body_length: {torso: 2.0}}", "task.variant.body_length"),
    ("{body_mass: {torso: -1}}", "task.variant.body_mass.torso"),
])
def test_a_bad_variant_is_one_line_naming_the_key(variant, key):
    with pytest.raises(ConfigError) as err:
        prepare(compose_job(["task=gym", "task.id=HalfCheetah-v5", f"task.variant={variant}"]))
    assert str(err.value).startswith(key + ":") and "\n" not in str(err.value)


def test_the_continuous_report_summarises_its_cells_from_the_run_tables(tmp_path):
    """Two tiny cells run as commands.sh runs them (evolve, then agent=rule on a changed Pendulum); the report's
    medians are recomputed here from the online tables."""
    import pandas as pd

    from plasticrl.api import run_config
    from plasticrl.report.continuous import write_continuous

    tiny = ["+experiment=continuous", "task.id=Pendulum-v1", "policy.hidden=[4]", "task.max_steps=20", "optimizer.population=4",
            "evolution.generations=1", "evaluation.trials=3", "threads=1", "evaluation.progress=false"]
    root = tmp_path / "grid"
    for rule in ("eq3", "static"):
        d = root / "Pendulum-v1" / rule / "s0"
        run_config(compose_job([*tiny, f"rule={rule}"]), d)
        run_config(compose_job([*tiny, f"rule={rule}", "agent=rule", f"agent.weights={d / 'rule_final.json'}",
                                "agent.label=rule_final", "+task.kwargs.g=12.0"]), d / "ood")
        for sub in (d, d / "ood"):  # Hydra's own record of the run (the CLI writes it; run_config does not)
            (sub / ".hydra").mkdir()
            (sub / ".hydra" / "overrides.yaml").write_text("- rule=" + rule + "\n")
    (root / "Pendulum-v1" / "eq3" / "s0" / ".hydra" / "config.yaml").write_text(
        "task: {name: '${.id}', id: Pendulum-v1, max_steps: 20, fitness: {trials: 1, episodes: 3, last: 1}}\n"
        "rule: {name: eq3}\noptimizer: {name: openai_es, population: 4}\nevolution: {generations: 1}\n"
        "evaluation: {last: 1}\nseed: 0\n")
    (root / "Pendulum-v1" / "static" / "s0" / ".hydra" / "config.yaml").write_text(
        (root / "Pendulum-v1" / "eq3" / "s0" / ".hydra" / "config.yaml").read_text().replace("name: eq3", "name: static"))
    for rule in ("eq3", "static"):
        (root / "Pendulum-v1" / rule / "s0" / "ood" / ".hydra" / "config.yaml").write_text("task: {kwargs: {g: 12.0}}\n")
    write_continuous(root, tmp_path / "out", draw=False)
    cells = pd.read_csv(tmp_path / "out" / "cells.csv")
    assert list(cells["rule"]) == ["eq3", "static"] and set(cells["task"]) == {"Pendulum-v1"}
    for _, row in cells.iterrows():
        d = root / "Pendulum-v1" / row["rule"] / "s0"
        for col, path in (("test_median", d / "online.parquet"), ("ood_median", d / "ood" / "online.parquet")):
            df = pd.read_parquet(path)
            df = df[df["agent"] == "rule_final"]
            last = df[df["episode"] == df["episode"].max()]
            assert row[col] == pytest.approx(float(np.median(last["return"])), rel=1e-12)
        assert row["genome"] == (6 if row["rule"] == "eq3" else (3 + 1) * 4 + (4 + 1 + 1) * 1)  # static: [3, 4, 1], recurrent
    assert "U-test" in (tmp_path / "out" / "continuous.md").read_text()


def test_the_api_makes_a_box_task_as_the_cli_does():
    from plasticrl.api import make_task

    t = make_task("gym", id="Pendulum-v1")
    assert t.box and t.n_actions == 1 and t.n_synapses == (3 + 1 + 1) * 1 and t.deep is not None
    assert make_task("gym", id="CartPole-v1").deep is None  # the paper's policy on a Discrete env: the kernel it had
