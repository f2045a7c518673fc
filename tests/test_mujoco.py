"""MuJoCo through gymnasium (the ``mujoco`` extra) and ``task.variant``, a body the rule never trained on (issue 35).
Skipped where the extra is not installed; the one-line error without it is tested either way."""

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


@needs_mujoco
@pytest.mark.parametrize("env_id", ["HalfCheetah-v5", "Hopper-v5", "Ant-v5"])
def test_mujoco_envs_run_on_a_deep_plastic_policy(env_id):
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
