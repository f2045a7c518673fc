"""A task family from outside the package (examples/families/pendulum_family.py, issue 21 item 4):
stepped against gymnasium's own Pendulum-v1, run by both kernels with byte-identical numbers, through the
CLI (evolve, test, SARSA) and the gymnasium wrapper; an unknown or malformed family is a one-line error."""

import sys
import textwrap

import numpy as np
import pandas as pd
import pytest

from plasticrl.config import compose
from plasticrl.kernels.envs import build_task
from plasticrl.kernels.envs.core import env_observe, env_reset, env_step
from plasticrl.kernels.envs.family import FamilyHandle, add_search_dir, load_family
from plasticrl.errors import ConfigError
from tests.conftest import ROOT, some_slow

CONF = ROOT / "examples" / "families" / "conf"
TORQUES = (-2.0, 0.0, 2.0)


def pendulum(observability="partial", *overrides):
    return build_task(compose(["task=pendulum", *overrides], config_dir=str(CONF)).task, observability)


@pytest.mark.parametrize("start", [(np.pi, 0.0), (0.3, -1.0), (-2.9, 7.5)])
def test_pendulum_steps_as_gymnasium_pendulum_v1(start):
    """State (exactly), reward and observation step by step against gymnasium's own Pendulum-v1: 300 steps
    pumping energy (torque along the velocity, up to the speed limit), then 100 random torques."""
    gym = pytest.importorskip("gymnasium")
    task = pendulum("full", f"task.physics.start_theta={start[0]}", f"task.physics.start_theta_dot={start[1]}")
    assert isinstance(task.family_id, FamilyHandle) and task.n_actions == 3
    params = task.levels[0]
    state = np.zeros(4)
    env_reset(task.family_id, state, params)
    ref = gym.make("Pendulum-v1").unwrapped
    ref.reset(seed=0)
    ref.state = np.array(start, dtype=np.float64)
    np.testing.assert_array_equal(state[:2], ref.state)
    rng = np.random.default_rng(7)
    obs = np.zeros(3)
    speeds = []
    for t in range(400):
        a = (2 if state[1] >= 0 else 0) if t < 300 else int(rng.integers(3))
        r, done = env_step(task.family_id, state, a, params)
        o, r_ref, terminated, truncated, _ = ref.step(np.array([TORQUES[a]], dtype=np.float32))
        np.testing.assert_array_equal(state[:2], ref.state)  # the same float operations in the same order
        # gymnasium's 0.001 * u**2 is float32 (u is its float32 action): 1.9e-10 apart at |u| = 2
        assert abs(r - r_ref) <= 1e-9 and done is False and not terminated
        env_observe(task.family_id, state, task.obs_idx, task.obs_center, task.obs_half, obs)
        np.testing.assert_allclose(obs * task.obs_half, o, rtol=0, atol=1e-6)  # gymnasium's observation is float32
        speeds.append(state[1])
    assert max(np.abs(speeds)) == 8.0  # the clip was exercised


def test_partial_observability_is_the_angle_without_its_velocity():
    task = pendulum()
    assert task.obs_names == ("cos_theta", "sin_theta", "theta_dot") and task.state_names == ("theta", "theta_dot")
    assert list(task.obs_idx) == [0, 1]
    state = np.array([0.5, 3.0, 0.0, 0.0])
    out = np.zeros(2)
    env_observe(task.family_id, state, task.obs_idx, task.obs_center, task.obs_half, out)
    np.testing.assert_array_equal(out, [np.cos(0.5), np.sin(0.5)])
    import plasticrl

    api = plasticrl.make_task("pendulum", config_dir=str(CONF), max_steps=50)  # the Python API finds it too
    assert api.family_id == task.family_id and api.max_steps == 50


@pytest.mark.parametrize("update", some_slow(["async", "sync"], fast=(0,)))  # sync on lanes: test_lanes.py
def test_both_kernels_give_byte_identical_numbers(update):
    """Scalar and lanes kernels on the outside family: returns, steps, final weights and tie logs."""
    from plasticrl.kernels.rule import RuleSettings
    from plasticrl.engine.simulate import Simulator

    task = pendulum()
    rule = RuleSettings(update=update, state_reset="episode" if update == "sync" else "step")
    W = np.random.default_rng(1).normal(size=(12, rule.n_weights))
    jobs = [Simulator(task, rule, kernel=k).run_jobs(W, np.arange(12), np.arange(12), np.zeros(12), 4, seed=3)
            for k in ("scalar", "lanes")]
    for a, b in zip(*jobs):
        assert a.tobytes() == b.tobytes()
    assert len(np.unique(jobs[0].returns[:, -1])) > 1  # the rules differ: nothing trivially equal


def test_gymnasium_wrapper_runs_the_outside_family():
    gym = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    from plasticrl.gym.envs import make_env

    env = make_env("pendulum", "full", config_dir=str(CONF))
    np.testing.assert_array_equal(env.observation_space.low, [-1.0, -1.0, -1.0])
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0)
    ref = gym.make("Pendulum-v1").unwrapped
    ref.reset(seed=0)
    ref.state = info["state"].copy()
    n = 0
    while True:
        a = n % 3
        obs, r, terminated, truncated, info = env.step(a)
        o, r_ref, *_ = ref.step(np.array([TORQUES[a]], dtype=np.float32))
        np.testing.assert_array_equal(info["state"], ref.state)
        np.testing.assert_allclose(obs * env.task.obs_half, o, atol=1e-6)
        n += 1
        if terminated or truncated:
            break
    assert (n, terminated, truncated) == (200, False, True)


def _family_module(tmp_path, name, body):
    (tmp_path / "conf").mkdir(exist_ok=True)
    (tmp_path / f"{name}.py").write_text(textwrap.dedent(body))
    add_search_dir(tmp_path / "conf")


GOOD = """
    from numba import njit
    from plasticrl.kernels.simd.generic import ld, splat, st
    STATE_NAMES = ("x",)
    PARAM_NAMES = ("n_actions",)
    @njit
    def reset(state, params):
        state[0] = 0.0
    @njit
    def step(state, action, params, z=0.0, mc=0):
        return splat(-1.0, z), splat(0.0, z) != 0.0
"""


@pytest.mark.parametrize("name, body, message", [
    ("fam21_no_step", GOOD.replace("def step", "def stepp"), "step must be a numba @njit function, got NoneType"),
    ("fam21_plain", GOOD.replace("@njit\n    def step", "def step"), "step must be a numba @njit function, got function"),
    ("fam21_names", GOOD.replace('("x",)', '"x"'), "STATE_NAMES must be a non-empty tuple of distinct names"),
    ("fam21_long", GOOD.replace('("x",)', '("a", "b", "c", "d", "e")'), "at most 4 state variables, got 5"),
    ("fam21_nact", GOOD.replace('("n_actions",)', '("force",)'), "PARAM_NAMES must include 'n_actions'"),
    ("fam21_obs", GOOD + "\n    OBS_NAMES = ('y',)\n", "observable must be a numba @njit function"),
    ("fam21_raises", "raise RuntimeError('boom\\nsecond line')\n", "fails to import: RuntimeError: boom"),
])
def test_a_malformed_family_is_a_one_line_error(tmp_path, name, body, message):
    _family_module(tmp_path, name, body)
    with pytest.raises(ConfigError) as err:
        load_family(name)
    text = str(err.value)
    assert text.startswith("task.family: ") and message in text and "\n" not in text


def _task_cfg(family):
    return {"name": "t", "family": family, "max_steps": 10, "physics": {"n_actions": 2},
            "observation": {"center": [0.0], "half_range": [1.0], "partial": ["x"]}}


@pytest.mark.parametrize("name, step, message", [
    ("fam21_branchy", "if ld(state, 0, z) > 0.0:\n            st(state, 0, 1.0)\n        return splat(-1.0, z), splat(0.0, z) != 0.0",
     "reset/step/observable do not compile for a float state row and a lane vector: TypingError"),
    ("fam21_triple", "return -1.0, False, 0", "do not compile"),
    ("fam21_scalar_done", "return -1.0, False", "vwhere(Literal[bool](False), float64, float64)"),
])
def test_a_family_that_does_not_compile_for_both_kernels_is_a_one_line_error(tmp_path, name, step, message):
    """A step that branches on a comparison (no lane mask is a bool) or returns the wrong shape fails at
    build_task, before anything runs, on one line."""
    _family_module(tmp_path, name, GOOD.replace("return splat(-1.0, z), splat(0.0, z) != 0.0", step))
    load_family(name)  # the declarations are fine
    with pytest.raises(ConfigError) as err:
        build_task(_task_cfg(name))
    text = str(err.value)
    assert text.startswith(f"task.family: family module {name!r}: ") and message in text and "\n" not in text


def test_a_good_outside_family_builds_and_steps(tmp_path):
    _family_module(tmp_path, "fam21_ok", GOOD)
    task = build_task(_task_cfg("fam21_ok"))
    state = np.ones(4)
    env_reset(task.family_id, state, task.levels[0])
    assert state[0] == 0.0 and env_step(task.family_id, state, 1, task.levels[0]) == (-1.0, False)


@pytest.mark.parametrize("name", ["no_such_family_21", "pkg21.nothing", "3d", "", 7])
def test_an_unknown_family_is_a_one_line_error(name):
    with pytest.raises(ConfigError) as err:
        load_family(name)
    assert str(err.value).startswith("task.family: ") and "\n" not in str(err.value)


def test_an_outside_family_found_beside_the_config_dir_and_the_builtins_unchanged(tmp_path):
    _family_module(tmp_path, "fam21_good", GOOD)
    handle, module = load_family("fam21_good")
    assert isinstance(handle, FamilyHandle) and module.STATE_NAMES == ("x",) and handle.module is module
    assert load_family("mountain_car")[0] == 0
    import pickle

    assert pickle.loads(pickle.dumps(handle)) == handle  # a Ray worker or second process gets the same family
    assert "fam21_good" in sys.modules


# --------------------------------------------------------------------------------------------------------
# the CLI: evolve + test on both kernels (byte-identical tables), SARSA, an unknown family
# --------------------------------------------------------------------------------------------------------
def _cli(*args, env):
    from tests.test_cli import plasticrl

    return plasticrl("--config-dir", str(CONF), "task=pendulum", *args, env=env)


def test_cli_evolves_and_tests_the_outside_family_on_both_kernels_with_identical_tables(tmp_path, cli_env):
    tables = {}
    for kernel in ("scalar", "lanes"):
        out = tmp_path / kernel
        res = _cli("evolution.trials=1", "evolution.generations=2", "optimizer.population=12", "evaluation.trials=5",
                   "evaluation.episodes=3", "evaluation.memo=false", "evaluation.progress=false",
                   f"evaluation.kernel={kernel}", f"hydra.run.dir={out}", env=cli_env)
        assert res.returncode == 0, res.stderr
        frames = [pd.read_parquet(out / f) for f in ("evolution.parquet", "online.parquet")]
        tables[kernel] = [f.drop(columns=[c for c in f.columns if c == "wall_s"]) for f in frames]  # the clock differs
    for a, b in zip(tables["scalar"], tables["lanes"]):
        pd.testing.assert_frame_equal(a, b)
    online = tables["lanes"][1]
    assert set(online["task"]) == {"pendulum"} and len(online) == 2 * 5 * 3 and (online["steps"] == 200).all()
    assert (online["return"] < 0).all()


def test_cli_sarsa_on_the_outside_family(tmp_path, cli_env):
    out = tmp_path / "sarsa"
    res = _cli("agent=sarsa", "evaluation.trials=2", "evaluation.episodes=3", "evaluation.progress=false",
               f"hydra.run.dir={out}", env=cli_env)
    assert res.returncode == 0, res.stderr
    df = pd.read_parquet(out / "online.parquet")
    assert len(df) == 6 and (df["steps"] == 200).all() and np.isfinite(df["return"]).all()


def test_cli_unknown_family_one_line_exit_2_nothing_written(tmp_path, cli_env):
    out = tmp_path / "bad"
    res = _cli("task.family=pendulum_familyy", f"hydra.run.dir={out}", env=cli_env)
    assert res.returncode == 2 and not out.exists()
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "task.family: unknown family 'pendulum_familyy'" in lines[0], res.stderr
