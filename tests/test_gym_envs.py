"""The gymnasium environments (plasticrl.gym.envs) against the kernels they wrap and gymnasium itself.

Each registered id passes gymnasium's ``check_env``; a rollout through the env equals, observation by
observation and reward by reward, the same actions fed to ``env_reset`` / ``env_step`` / ``observe``
directly (with the trial loop's ``t >= max_steps`` cap); mountain car's states equal gymnasium's
``MountainCar-v0`` update; the NS schedule, the reset options, truncation and the observation bounds
are checked exactly.
"""

import functools
import importlib.util
import math
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hydra.errors import ConfigCompositionException

import plasticrl.gym.envs as ge
from plasticrl.kernels.envs.core import MAX_STATE, env_reset, env_step, observe
from plasticrl.errors import ConfigError

IDS = tuple(ge.ENV_IDS)
OBS = ("partial", "full")
MOUNTAIN_CARS = ("plasticrl/MountainCar-v0", "plasticrl/MountainCarVP-v0", "plasticrl/NSMountainCar-v0")
# check_env's warnings we accept: cart pole's velocities are unbounded (gymnasium's CartPole warns too)
ALLOWED_WARNINGS = {
    "plasticrl/CartPole-v0": ("observation space minimum value is -infinity", "observation space maximum value is infinity"),
}

ge.register_envs()


@functools.cache
def _made(env_id, observability):
    """``gymnasium.make(env_id)``, composed once per id (Hydra's compose is the slow part)."""
    env = gym.make(env_id, observability=observability)
    assert isinstance(env.unwrapped, ge.PlasticEnv)
    return env


def _task(env_id, observability):
    return _made(env_id, observability).unwrapped.task


def _env(env_id, observability="partial"):
    """A fresh env on the cached task."""
    return ge.PlasticEnv(_task(env_id, observability))


@pytest.mark.parametrize("observability", OBS)
@pytest.mark.parametrize("env_id", IDS)
def test_check_env(env_id, observability):
    env = _made(env_id, observability).unwrapped  # with its spec: check_env tests the render modes then
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    allowed = ALLOWED_WARNINGS.get(env_id, ())
    unexpected = [str(w.message) for w in caught if not any(a in str(w.message) for a in allowed)]
    assert not unexpected
    assert env.observation_space.dtype == np.float64 and env.observation_space.shape == (env.task.obs_dim,)
    assert env.action_space == gym.spaces.Discrete(env.task.n_actions)


def _kernel_rollout(task, level, actions):
    """The trial loop's episode, by hand: observations, rewards, terminal flags and states per step."""
    params = task.levels[level]
    state = np.zeros(MAX_STATE)
    env_reset(task.family_id, state, params)
    obs = np.empty(task.obs_dim)
    observe(state, task.obs_idx, task.obs_center, task.obs_half, obs)
    out = [(obs.copy(), None, False, state[: len(task.state_names)].copy())]
    t = 0
    while True:
        r, done = env_step(task.family_id, state, int(actions[t]), params)
        t += 1
        observe(state, task.obs_idx, task.obs_center, task.obs_half, obs)
        out.append((obs.copy(), r, done, state[: len(task.state_names)].copy()))
        if done or t >= task.max_steps:
            return out


@pytest.mark.parametrize("observability", OBS)
@pytest.mark.parametrize("env_id", IDS)
def test_rollout_equals_kernels(env_id, observability):
    env = _env(env_id, observability)
    task = env.task
    episode = 160  # NS: block 3, p = 1 (gravity 0.005); the stationary tasks have one level
    level = (episode // task.block) % task.levels.shape[0]
    actions = np.random.default_rng(7).integers(task.n_actions, size=min(task.max_steps, 5000))
    ref = _kernel_rollout(task, level, actions)

    obs, info = env.reset(options={"episode": episode})
    assert info["episode"] == episode
    np.testing.assert_array_equal(obs, ref[0][0])
    np.testing.assert_array_equal(info["state"], ref[0][3])
    for t, (r_obs, r_rew, r_done, r_state) in enumerate(ref[1:], start=1):
        obs, rew, terminated, truncated, info = env.step(actions[t - 1])
        np.testing.assert_array_equal(obs, r_obs)
        np.testing.assert_array_equal(info["state"], r_state)
        assert obs.dtype == np.float64 and env.observation_space.contains(obs)
        assert rew == r_rew and terminated is bool(r_done)
        assert truncated is (not r_done and t == task.max_steps)
    assert terminated or truncated  # the env ended where the trial loop's episode ended
    if env_id in ("plasticrl/MountainCar-v0", "plasticrl/Acrobot-v0"):
        assert truncated and len(ref) == task.max_steps + 1  # random actions never reach these goals
    if env_id == "plasticrl/CartPole-v0":
        assert terminated and len(ref) < 200  # random bang-bang forces drop the pole quickly


def _pump(v):
    """Throttle with the velocity: swings the car up to the goal in ~100 steps."""
    return 2 if v >= 0.0 else 0


@pytest.mark.parametrize(("env_id", "level"), [(MOUNTAIN_CARS[0], 0), (MOUNTAIN_CARS[1], 0), (MOUNTAIN_CARS[2], 0),
                                               (MOUNTAIN_CARS[2], 1), (MOUNTAIN_CARS[2], 3)])
def test_mountain_car_matches_gymnasium(env_id, level):
    env = _env(env_id, "full")
    task = env.task
    gym_env = gym.make("MountainCar-v0").unwrapped  # unwrapped: no 200-step TimeLimit
    gym_env.reset(seed=0)
    gym_env.gravity = task.levels[level, 1]  # the NS schedule varies gravity only
    _, info = env.reset(options={"level": level})
    assert info["state"][0] == pytest.approx(-math.pi / 6) and info["state"][1] == 0.0
    gym_env.state = info["state"].copy()  # gymnasium starts at U(-0.6, -0.4)
    rng = np.random.default_rng(3)
    for t in range(1000):
        a = int(rng.integers(3)) if t < 100 else _pump(info["state"][1])
        _, rew, terminated, truncated, info = env.step(a)
        _, g_rew, g_terminated, _, _ = gym_env.step(a)
        # the same update (to rounding of cos), goal step included; gymnasium's goal is x >= 0.5
        np.testing.assert_allclose(info["state"], gym_env.state, rtol=0, atol=1e-12)
        assert g_rew == -1.0 and not truncated
        assert terminated is bool(info["state"][0] > 0.5)
        if terminated:
            break
        assert rew == -1.0 and not g_terminated
    assert terminated and g_terminated, "the pumping policy reaches the goal"
    fast = abs(info["state"][1]) > 0.005
    assert rew == (-100.0 if env_id != MOUNTAIN_CARS[0] and fast else 0.0)  # gymnasium: -1
    if env_id != MOUNTAIN_CARS[0]:
        assert fast  # the pumped car arrives fast: the VP penalty is what was tested


def test_ns_schedule_over_resets():
    env = _env("plasticrl/NSMountainCar-v0")
    task = env.task
    expected = [0.0] * 50 + [0.5] * 50 + [0.0] * 50 + [1.0] * 50 + [0.5] * 50 + [1.0] * 50 + [0.0] * 10
    x0 = -math.pi / 6
    for ep, p in enumerate(expected):
        _, info = env.reset(seed=0) if ep == 0 else env.reset()
        assert info["episode"] == ep and info["level"] == p
        # the physics follow the level: coasting (a = 1) from rest, v = -0.005 p cos(3 x0)
        _, _, _, _, info = env.step(1)
        assert info["state"][1] == pytest.approx(-0.005 * p * math.cos(3 * x0), rel=1e-12, abs=1e-18)
    assert expected == list(task.level_of_episode(len(expected)))

    _, info = env.reset(options={"episode": 150})
    assert (info["episode"], info["level"]) == (150, 1.0)
    _, info = env.reset()
    assert (info["episode"], info["level"]) == (151, 1.0)
    _, info = env.reset(options={"level": 3})
    assert (info["episode"], info["level"]) == (152, 1.0)  # the counter still moves on
    _, info = env.reset(options={"episode": 10, "level": 3})
    assert (info["episode"], info["level"]) == (10, 1.0)
    _, info = env.reset()
    assert (info["episode"], info["level"]) == (11, 0.0)
    _, info = env.reset(seed=5)  # a seeded reset starts a new trial
    assert (info["episode"], info["level"]) == (0, 0.0)
    for bad in ({"level": 6}, {"level": -1}, {"level": 1.5}, {"episode": -1}, {"episode": 2.5}, {"levels": 1}):
        with pytest.raises(ValueError):
            env.reset(options=bad)


def test_stationary_level_is_none():
    env = _env("plasticrl/Acrobot-v0")
    _, info = env.reset(options={"level": 0})
    assert info["level"] is None and info["episode"] == 0
    with pytest.raises(ValueError):
        env.reset(options={"level": 1})


def test_truncation_and_episode_end():
    env = gym.make("plasticrl/Acrobot-v0", max_steps=5)
    assert env.unwrapped.task.max_steps == 5
    env.reset(seed=0)
    flags = [env.step(0)[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]
    with pytest.raises(RuntimeError):
        env.unwrapped.step(0)  # the episode is over
    with pytest.raises(RuntimeError):
        ge.PlasticEnv(env.unwrapped.task).step(0)  # never began
    env.reset()
    for bad in (3, -1, 0.5):  # acrobot has 3 actions
        with pytest.raises(ValueError):
            env.unwrapped.step(bad)

    # a terminal step at exactly max_steps is terminated, not truncated (the trial loop's `done or t >= max`)
    cp = _env("plasticrl/CartPole-v0")
    cp.reset()
    n = 1
    while not cp.step(0)[2]:
        n += 1
    short = ge.make_env("cart_pole", max_steps=n)
    short.reset()
    for t in range(1, n + 1):
        _, _, terminated, truncated, _ = short.step(0)
    assert terminated and not truncated


def test_overrides_reach_the_physics():
    base = _env("plasticrl/MountainCar-v0")
    env = gym.make("plasticrl/MountainCar-v0", overrides={"physics.force": 0.002}, max_steps=7).unwrapped
    assert env.task.max_steps == 7 and env.task.levels[0, 0] == 0.002
    base.reset()
    env.reset()
    v_base, v_env = base.step(2)[4]["state"][1], env.step(2)[4]["state"][1]
    assert v_env - v_base == pytest.approx(0.001, rel=1e-9)  # twice the push
    with pytest.raises(ConfigCompositionException, match="no_such_constant"):
        ge.make_env("mountain_car", overrides={"physics.no_such_constant": 1.0})
    with pytest.raises(ConfigError, match="observability"):
        ge.make_env("mountain_car", observability="none")


@pytest.mark.parametrize("env_id", IDS)
def test_registered_ids(env_id):
    env = _made(env_id, "partial")
    assert env.spec.id == env_id and env.spec.max_episode_steps is None
    assert env.spec.kwargs["name"] == ge.ENV_IDS[env_id]
    assert not any(isinstance(w, gym.wrappers.TimeLimit) for w in _wrappers(env))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ge.register_envs()  # idempotent
    assert not caught


def _wrappers(env):
    while isinstance(env, gym.Wrapper):
        yield env
        env = env.env


def test_acrobot_observability_dims():
    full, part = _made("plasticrl/Acrobot-v0", "full"), _made("plasticrl/Acrobot-v0", "partial")
    assert full.observation_space.shape == (4,) and full.reset(seed=0)[0].shape == (4,)
    assert part.observation_space.shape == (2,) and part.reset(seed=0)[0].shape == (2,)
    assert part.unwrapped.task.obs_idx.tolist() == [0, 1]  # the angles


def test_observation_bounds_are_tight():
    # the extreme states each family can reach map through observe exactly onto the Box's bounds
    extremes = {
        "plasticrl/MountainCar-v0": ([-1.2, -0.07], [0.6, 0.07]),
        "plasticrl/Acrobot-v0": ([-math.pi, -math.pi, -4 * math.pi, -9 * math.pi], [math.pi, math.pi, 4 * math.pi, 9 * math.pi]),
    }
    for env_id, (lo, hi) in extremes.items():
        task = _task(env_id, "full")
        space = ge.PlasticEnv(task).observation_space
        for s, bound in ((lo, space.low), (hi, space.high)):
            out = np.empty(task.obs_dim)
            observe(np.array(s + [0.0] * (MAX_STATE - len(s))), task.obs_idx, task.obs_center, task.obs_half, out)
            np.testing.assert_array_equal(out, bound)
    # the wall: driving into it stops the car on min_position, the Box's low edge
    env = _env("plasticrl/MountainCar-v0")
    _, info = env.reset()
    for _ in range(1000):  # pumping reaches the (lower) left wall before the goal
        obs, _, _, _, info = env.step(_pump(info["state"][1]))
        if info["state"][0] == -1.2:
            break
    assert obs[0] == env.observation_space.low[0] and env.observation_space.contains(obs)
    space = _env("plasticrl/CartPole-v0", "full").observation_space
    assert np.all(np.isinf(space.low)) and np.all(np.isinf(space.high))


def test_imports_without_gymnasium(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium", None)  # `import gymnasium` now raises ImportError
    monkeypatch.setitem(sys.modules, "gymnasium.spaces", None)
    spec = importlib.util.spec_from_file_location("plasticrl._gym_envs_no_gymnasium", ge.__file__)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.gymnasium is None
    assert mod.register_envs() is None
    with pytest.raises(ImportError, match="gymnasium"):
        mod.PlasticEnv(_task("plasticrl/Acrobot-v0", "partial"))
