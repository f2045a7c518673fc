"""Task dynamics against gymnasium's classic-control reference implementations.

Where the physics coincide the states must agree to 1e-9 over long random action sequences; where we
deliberately differ (start state, goal test, goal reward, integrator), the difference is tested.
"""

import math

import gymnasium as gym
import numpy as np
import pytest

from plasticrl.kernels.envs import acrobot as _ac, build_task
from plasticrl.kernels.envs.core import env_reset, env_step, observe
from plasticrl.errors import ConfigError

from .conftest import compose_cfg, make_task


def _ours(task, level=0):
    params = task.levels[level]
    state = np.zeros(4)
    env_reset(task.family_id, state, params)
    return state, params


def test_mountain_car_matches_gymnasium():
    task = make_task("mountain_car")
    env = gym.make("MountainCar-v0").unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for episode in range(5):
        state, params = _ours(task)
        env.state = np.array(state[:2])
        for _ in range(400):
            a = int(rng.integers(3))
            r, done = env_step(task.family_id, state, a, params)
            obs, gr, gdone, _, _ = env.step(a)
            np.testing.assert_allclose(state[:2], env.state, rtol=0, atol=1e-12)
            if gdone or done:
                break


def test_mountain_car_paper_differences():
    task = make_task("mountain_car")
    state, params = _ours(task)
    assert state[0] == pytest.approx(-math.pi / 6) and state[1] == 0.0  # gymnasium: U(-0.6, -0.4)
    # the goal step pays 0 (gymnasium: -1) and the goal test is strict (gymnasium: >=)
    state[:2] = [0.49, 0.05]
    r, done = env_step(task.family_id, state, 2, params)
    assert done and r == 0.0
    incl = make_task("mountain_car", "partial", "task.physics.goal_inclusive=1").levels[0]
    for p, expect in ((params, False), (incl, True)):
        # a car on the goal line whose velocity exactly cancels gravity's pull stays on x = 0.5
        s = np.array([0.5, p[1] * math.cos(1.5), 0, 0])  # v + (-gravity * cos(3x)) == 0 exactly
        r, done = env_step(task.family_id, s, 1, p)
        assert s[0] == 0.5 and done is expect


def test_velocity_penalty():
    vp = make_task("mountain_car_vp")
    s = np.array([0.49, 0.05, 0, 0])
    r, done = env_step(vp.family_id, s, 2, vp.levels[0])
    assert done and r == -100.0
    s = np.array([0.4999, 0.004, 0, 0])
    r, done = env_step(vp.family_id, s, 1, vp.levels[0])
    assert done and r == 0.0 and abs(s[1]) <= 0.005


def test_ns_schedule_gravity_and_blocks():
    ns = make_task("ns_mountain_car")
    grav = ns.levels[:, 1]
    np.testing.assert_allclose(grav, 0.005 * np.array([0, 0.5, 0, 1, 0.5, 1]))
    p = ns.level_of_episode(650)
    assert list(p[[0, 49, 50, 100, 150, 200, 250, 299, 300, 649]]) == [0, 0, 0.5, 0, 1, 0.5, 1, 1, 0, 0]
    # Figure 2B's schedule is data: five levels in 10-episode blocks
    gen = make_task("ns_mountain_car", "partial", "task.schedule.levels=[0,0.25,0.5,0.75,1]", "task.schedule.block=10")
    assert list(gen.level_of_episode(60)[::10]) == [0, 0.25, 0.5, 0.75, 1, 0]


def _acrobot_pair(integrator="0"):
    task = make_task("acrobot", "partial", f"task.physics.integrator={integrator}")
    env = gym.make("Acrobot-v1").unwrapped
    env.reset(seed=0)
    state, params = _ours(task)
    env.state = np.array(state)
    return task, env, state, params


def test_acrobot_rk4_matches_gymnasium():
    task, env, state, params = _acrobot_pair()
    rng = np.random.default_rng(1)
    for _ in range(500):
        a = int(rng.integers(3))
        r, done = env_step(task.family_id, state, a, params)
        _, gr, gdone, _, _ = env.step(a)
        np.testing.assert_allclose(state, env.state, rtol=0, atol=1e-9)
        assert done == gdone and r == gr
        if done:
            break


def test_acrobot_start_and_book_euler_differs():
    task, env, state, params = _acrobot_pair("1")
    assert np.all(state == 0.0)  # gymnasium draws U(-0.1, 0.1)^4
    for _ in range(20):
        env_step(task.family_id, state, 2, params)
        env.step(2)
    diff = np.abs(state - env.state).max()
    assert 1e-4 < diff < 0.5  # 4 Euler steps of 0.05 s: same physics, a different integrator


def test_acrobot_goal_is_tip_above_first_joint_by_one_link():
    task = make_task("acrobot")
    s = np.array([math.pi, 0.0, 0.0, 0.0])  # pointing straight up: tip 2 above the pivot
    _, done = env_step(task.family_id, s, 1, task.levels[0])
    assert done


def _acrobot_params(*overrides):
    return make_task("acrobot", "partial", *overrides).levels[0].copy()


def test_acrobot_rl_library_coriolis_sign_is_the_book_with_w1_negated():
    # RL-Library's phi1 = -(a w2^2 - b w1 w2) + ... ; the book's -a w2^2 - b w1 w2 + ...; w1 enters ddt2 only squared
    book = _acrobot_params()
    rl = _acrobot_params("task.physics.coriolis_sign=1")
    for t1, t2, w1, w2 in [(0.3, 1.1, 2.0, -3.0), (-2.0, 0.4, -1.5, 5.0), (1.0, 0.0, 3.0, 3.0)]:
        got = _ac._accel(t1, t2, w1, w2, 1.0, rl)
        want = _ac._accel(t1, t2, -w1, w2, 1.0, book)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert not np.allclose(_ac._accel(0.3, 1.1, 2.0, -3.0, 1.0, rl), _ac._accel(0.3, 1.1, 2.0, -3.0, 1.0, book))


def test_acrobot_semi_implicit_moves_the_angles_in_the_first_substep():
    # from rest, one substep of h: explicit Euler leaves the angles, semi-implicit moves them by h^2 * acc
    common = ("task.physics.substeps=1",)
    explicit = _acrobot_params("task.physics.integrator=1", *common)
    semi = _acrobot_params("task.physics.integrator=2", *common)
    h = explicit[_ac.DT]
    acc = np.array(_ac._accel(0.0, 0.0, 0.0, 0.0, 1.0, explicit))
    s1, s2 = np.zeros(4), np.zeros(4)
    _ac.step(s1, 2, explicit)
    _ac.step(s2, 2, semi)
    np.testing.assert_allclose(s1, [0.0, 0.0, *(h * acc)], atol=1e-15)
    np.testing.assert_allclose(s2, [*(h * h * acc), *(h * acc)], atol=1e-15)


def test_acrobot_angle_limits_stop_a_joint_at_pi():
    wrap = _acrobot_params("task.physics.integrator=2")
    stop = _acrobot_params("task.physics.integrator=2", "task.physics.angle_limits=1")
    start = np.array([math.pi - 0.01, 0.3, 3.0, 0.5])  # the first link swings over the top
    s_wrap, s_stop = start.copy(), start.copy()
    _ac.step(s_wrap, 1, wrap)
    _ac.step(s_stop, 1, stop)
    assert -math.pi < s_wrap[0] < 0.0 and s_wrap[2] > 0.0  # wrapped round to the other side, still moving
    assert s_stop[0] == math.pi and s_stop[2] == 0.0  # held at the limit, stopped
    assert s_stop[1] == s_wrap[1] and s_stop[3] == s_wrap[3]  # the second joint stayed inside its range


def test_cart_pole_euler_matches_gymnasium():
    task = make_task("cart_pole", "partial", "task.physics.integrator=1", "task.physics.substeps=1")
    env = gym.make("CartPole-v1").unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(2)
    state, params = _ours(task)
    env.state = np.array(state)
    for _ in range(200):
        a = int(rng.integers(2))
        r, done = env_step(task.family_id, state, a, params)
        _, gr, gdone, _, _ = env.step(a)
        np.testing.assert_allclose(state, env.state, rtol=0, atol=1e-9)
        assert done == gdone and r == gr == 1.0
        if done:
            break


def test_cart_pole_failing_step_reward():
    for fail_reward in (1.0, 0.0, -1.0):
        task = make_task("cart_pole", "partial", f"task.physics.fail_reward={fail_reward}")
        s = np.array([0.0, 0.0, 0.2, 2.0])  # falling past 12 degrees within one step
        assert env_step(task.family_id, s, 1, task.levels[0]) == (fail_reward, True)
        s = np.zeros(4)
        assert env_step(task.family_id, s, 1, task.levels[0]) == (1.0, False)


def test_cart_pole_rk4_default_close_to_fine_euler():
    task = make_task("cart_pole")
    assert task.levels[0][6] == 0 and task.levels[0][7] == 2  # RK4, 2 x 0.01 s (Gomez et al. 2008)
    fine = make_task("cart_pole", "partial", "task.physics.integrator=1", "task.physics.substeps=2000")
    s1, p1 = _ours(task)
    s2, p2 = _ours(fine)
    assert s1[2] == pytest.approx(math.radians(4))
    for a in [1, 0, 0, 1, 1, 0, 1, 0, 0, 1]:
        env_step(task.family_id, s1, a, p1)
        env_step(fine.family_id, s2, a, p2)
    np.testing.assert_allclose(s1, s2, atol=2e-5)


def test_observation_scaling_and_partial():
    for name, n_partial in (("mountain_car", 1), ("acrobot", 2), ("cart_pole", 2)):
        part = make_task(name, "partial")
        full = make_task(name, "full")
        assert part.obs_dim == n_partial and full.obs_dim == len(full.state_names)
        assert "velocity" not in [part.state_names[i] for i in part.obs_idx]
    mc = make_task("mountain_car", "full")
    out = np.zeros(2)
    observe(np.array([0.6, -0.07, 0, 0]), mc.obs_idx, mc.obs_center, mc.obs_half, out)
    np.testing.assert_allclose(out, [1.0, -1.0])


@pytest.mark.parametrize(
    "override, key",
    [
        ("task.physics.n_actions=1", "task.physics.n_actions"),
        ("task.max_steps=0", "task.max_steps"),
        ("task.observation.partial=[speed]", "task.observation.partial"),
        ("task.schedule.block=0", "task.schedule.block"),
    ],
)
def test_bad_task_settings(override, key):
    cfg = compose_cfg("task=ns_mountain_car", override)
    with pytest.raises(ConfigError) as err:
        build_task(cfg.task, "partial")
    assert str(err.value).startswith(key) and "\n" not in str(err.value)
    with pytest.raises(ConfigError, match="observability"):
        build_task(cfg.task, "half")


@pytest.mark.parametrize(
    "task, override, key",
    [
        ("acrobot", "task.physics.integrator=3", "task.physics.integrator"),
        ("acrobot", "task.physics.coriolis_sign=0", "task.physics.coriolis_sign"),
        ("acrobot", "task.physics.angle_limits=2", "task.physics.angle_limits"),
        ("cart_pole", "task.physics.integrator=2", "task.physics.integrator"),
    ],
)
def test_bad_physics_switches(task, override, key):
    cfg = compose_cfg(f"task={task}", override)
    with pytest.raises(ConfigError) as err:
        build_task(cfg.task, "partial")
    assert str(err.value).startswith(key) and "must be one of" in str(err.value)
