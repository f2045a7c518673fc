"""SARSA(lambda): the update core on a chain, equality with the plain-Python reference, determinism,
thread independence, settings validation and a short mountain-car run."""

import numba
import numpy as np
import pytest
from omegaconf import OmegaConf

from plasticrl.kernels.envs import build_task
from plasticrl.errors import ConfigError
from plasticrl.sarsa import SarsaSettings, run_sarsa
from plasticrl.sarsa.agent import (
    q_values,
    sarsa_learn,
    select_action,
    traces_accumulate,
    traces_clear,
)
from plasticrl.sarsa.reference import reference_run_trial

from .conftest import compose_cfg

MC = compose_cfg("task=mountain_car")
MC_FULL = dict(OmegaConf.to_container(MC.sarsa.full))
MC_PARTIAL = dict(OmegaConf.to_container(MC.sarsa.partial))


def task_and_settings(name, obs):
    cfg = compose_cfg(f"task={name}")
    return build_task(cfg.task, obs), dict(OmegaConf.to_container(cfg.sarsa[obs]))


# --------------------------------------------------------------------------- the update core on a chain


class Learner:
    """The kernel's pieces (``select_action``, ``sarsa_learn``) driven from Python."""

    def __init__(self, memory, n_actions, n_tilings, alpha, lam, epsilon=0.0, gamma=1.0, seed=1, replacing=False):
        self.W = np.zeros(memory)
        self.pos = np.full(memory, -1, dtype=np.int32)
        self.tr_f = np.zeros(4096, dtype=np.int64)
        self.tr_e = np.zeros(4096)
        self.tr_n = np.zeros(1, dtype=np.int64)
        self.tr_min = np.full(1, 0.01)
        self.Q = np.zeros(n_actions)
        self.rng = np.array([seed], dtype=np.uint64)
        self.step = alpha / n_tilings
        self.gamma, self.lam, self.eps, self.replacing = gamma, lam, epsilon, replacing

    def begin(self, F):
        traces_clear(self.tr_f, self.pos, self.tr_n)
        q_values(self.W, F, self.Q)
        return select_action(self.Q, self.eps, self.rng)

    def learn(self, F, a, r, terminal, F_next):
        return sarsa_learn(self.W, self.tr_f, self.tr_e, self.pos, self.tr_n, self.tr_min, F, a, r, terminal,
                           F_next, self.Q, self.step, self.gamma, self.lam, self.eps, self.replacing, self.rng)


def chain_features(s, n_actions, n_tilings):
    """Tabular features: nT copies of a one-hot (state, action) code."""
    return np.array([[(s * n_actions + a) * n_tilings + j for j in range(n_tilings)] for a in range(n_actions)],
                    dtype=np.int64)


@pytest.mark.parametrize("lam,replacing", [(0.0, False), (0.9, False), (0.9, True)])
def test_learns_chain_to_its_optimal_return(lam, replacing):
    # states 0..5, start 0, action 1 moves right, 0 left (floored at 0); -1 a step, 0 on reaching 5
    n, nA, nT, cap = 6, 2, 4, 50
    agent = Learner(n * nA * nT, nA, nT, alpha=0.5, lam=lam, seed=3, replacing=replacing)
    returns = []
    for _ in range(60):
        s = 0
        F = chain_features(s, nA, nT)
        a = agent.begin(F)
        total, t = 0.0, 0
        while True:
            s = min(s + 1, n - 1) if a == 1 else max(s - 1, 0)
            done = s == n - 1
            r = 0.0 if done else -1.0
            total += r
            t += 1
            Fn = chain_features(s, nA, nT)
            a = agent.learn(F, a, r, done, Fn)
            if done or t >= cap:
                break
            F = Fn
        returns.append(total)
    assert returns[-10:] == [-(n - 2)] * 10  # 5 steps, the last pays 0
    # optimistic start: the values of the optimal path approach -(steps to go) from 0
    q0 = agent.W[chain_features(0, nA, nT)[1]].sum()
    assert q0 == pytest.approx(-(n - 2), abs=0.25)


def test_trace_list_accumulates_and_respects_its_cap():
    memory = 100
    pos = np.full(memory, -1, dtype=np.int32)
    tr_f = np.zeros(4, dtype=np.int64)
    tr_e = np.zeros(4)
    tr_n = np.zeros(1, dtype=np.int64)
    tr_min = np.full(1, 0.01)
    traces_accumulate(tr_f, tr_e, pos, tr_n, tr_min, np.array([3, 5, 3]), False)
    assert tr_n[0] == 2 and tr_e[pos[3]] == 2.0 and tr_e[pos[5]] == 1.0
    tr_e[pos[5]] = 0.0105  # just above the threshold
    traces_accumulate(tr_f, tr_e, pos, tr_n, tr_min, np.array([7, 8]), False)
    assert tr_n[0] == 4
    traces_accumulate(tr_f, tr_e, pos, tr_n, tr_min, np.array([9]), False)  # full: threshold up 10%, cull
    assert tr_min[0] == pytest.approx(0.011)
    assert pos[5] == -1 and tr_n[0] == 4 and tr_e[pos[9]] == 1.0
    assert sorted(tr_f[: tr_n[0]].tolist()) == [3, 7, 8, 9]
    traces_clear(tr_f, pos, tr_n)
    assert tr_n[0] == 0 and (pos == -1).all()


def test_tie_break_is_uniform_and_greedy_otherwise():
    rng = np.array([5], dtype=np.uint64)
    picks = [select_action(np.array([0.0, -1.0, 0.0]), 0.0, rng) for _ in range(3000)]
    assert set(picks) == {0, 2} and abs(np.mean(np.array(picks) == 0) - 0.5) < 0.05
    assert {select_action(np.array([-2.0, -1.0, -3.0]), 0.0, rng) for _ in range(50)} == {1}
    explore = [select_action(np.array([-2.0, -1.0, -3.0]), 0.3, rng) for _ in range(6000)]
    assert abs(np.mean(np.array(explore) != 1) - 0.2) < 0.03  # 0.3 random, 2/3 of them not the greedy one


# --------------------------------------------------------------------------- kernel == plain Python


@pytest.mark.parametrize("name,obs,over,episodes", [
    ("mountain_car", "full", {"lambda_": 0.5}, 10),
    ("mountain_car", "partial", {}, 2),
    ("acrobot", "partial", {}, 2),
    ("ns_mountain_car", "full", {}, 3),  # epsilon = 0.05
    ("ns_mountain_car", "full", {"traces": "replacing"}, 4),
    ("cart_pole", "full", {"q_init": 1000.0, "epsilon": 0.0}, 3),  # optimistic start, positive rewards
    ("mountain_car", "full", {"index": "exact"}, 10),  # collision-free: the reference keys weights by tile coordinates
    ("mountain_car", "full", {"index": "exact", "traces": "replacing"}, 10),
    ("acrobot", "partial", {"index": "exact"}, 2),
])
def test_kernel_equals_plain_python_reference(name, obs, over, episodes):
    task, s = task_and_settings(name, obs)
    s = {**s, **over}
    R, S = run_sarsa(task, s, 2, episodes, seed=11)
    r, st = reference_run_trial(task, s, episodes, seed=11, trial=1)
    assert R[1].tolist() == r and S[1].tolist() == st


# --------------------------------------------------------------------------- determinism, threads


def test_deterministic_per_seed():
    task, s = task_and_settings("mountain_car", "full")
    a = run_sarsa(task, s, 3, 30, seed=5)
    b = run_sarsa(task, s, 3, 30, seed=5)
    c = run_sarsa(task, s, 3, 30, seed=6)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])
    assert a[0].dtype == np.float64 and a[1].dtype == np.int64 and a[0].shape == (3, 30)
    assert not np.array_equal(a[0][0], a[0][1])  # trials have their own streams


def test_one_and_two_threads_identical():
    task, s = task_and_settings("mountain_car", "partial")
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = run_sarsa(task, s, 4, 20, seed=2)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = run_sarsa(task, s, 4, 20, seed=2)
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one[0], two[0]) and np.array_equal(one[1], two[1])


def test_trials_in_chunks_equal_one_run_and_a_stopped_test_resumes_from_its_saved_chunks(tmp_path, monkeypatch):
    """Cart pole's SARSA test (30 x 1000 episodes at the 100,000-step cap) takes hours: it runs in chunks of
    trials, each saved, and a rerun starts after them. The chunks are compared with one uninterrupted run."""
    import pandas as pd

    import plasticrl.jobs.sarsa as agent_sarsa
    from plasticrl.jobs.common import CHUNKS_KEY, TestSpec
    from plasticrl.runtime.io import online_frame

    task, s = task_and_settings("mountain_car", "partial")
    whole = run_sarsa(task, s, 4, 15, seed=3)
    parts = [run_sarsa(task, s, 2, 15, seed=3, first_trial=f) for f in (0, 2)]
    for i in (0, 1):
        assert np.array_equal(whole[i], np.concatenate([p[i] for p in parts]))
    expect = online_frame("sarsa_partial", task.name, whole[0][:3], whole[1][:3], seed=3, run="r")

    spec = TestSpec(trials=3, episodes=15, last=5, seed=3, progress=False, run="r")
    scratch = tmp_path / ".partial"
    calls = []
    real = agent_sarsa.run_sarsa

    def stops_after_one_chunk(*args, **kw):
        if calls:
            raise KeyboardInterrupt  # what a signal does between two chunks
        calls.append(kw["first_trial"])
        return real(*args, **kw)

    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)  # one trial per chunk
        monkeypatch.setattr(agent_sarsa, "run_sarsa", stops_after_one_chunk)
        with pytest.raises(KeyboardInterrupt):
            agent_sarsa.sarsa_online(task, s, spec, 1_000_000, "sarsa_partial", scratch=scratch)
        assert sorted(p.name for p in scratch.iterdir()) == [CHUNKS_KEY.format(label="sarsa_partial"), "sarsa_partial_trials_0_1.parquet"]
        monkeypatch.setattr(agent_sarsa, "run_sarsa", lambda *a, **kw: calls.append(kw["first_trial"]) or real(*a, **kw))
        df = agent_sarsa.sarsa_online(task, s, spec, 1_000_000, "sarsa_partial", scratch=scratch)
        assert calls == [0, 1, 2]  # the rerun ran trials 1 and 2 only
        pd.testing.assert_frame_equal(df, expect, check_categorical=False)
        saved = {p.name: p.read_bytes() for p in scratch.iterdir()}
        with pytest.raises(ConfigError, match=r"^hydra.run.dir: .*holds test chunks made with other settings"):
            agent_sarsa.sarsa_online(task, {**s, "alpha": 0.3}, spec, 1_000_000, "sarsa_partial", scratch=scratch)
        assert {p.name: p.read_bytes() for p in scratch.iterdir()} == saved  # nothing mixed in or overwritten
    finally:
        numba.set_num_threads(before)


# --------------------------------------------------------------------------- settings


@pytest.mark.parametrize("key,value", [
    ("alpha", 0.0), ("alpha", -0.1), ("lambda_", 1.5), ("lambda_", -0.1), ("epsilon", 1.2), ("epsilon", -0.5),
    ("tilings", 0), ("tilings", 2.5), ("intervals", 0), ("window", 2), ("window", -1), ("gamma", 1.1),
    ("gamma", -0.2), ("alpha", "fast"), ("window_action", "yes"), ("traces", "dutch"), ("alpha", None),
])
def test_bad_settings_rejected_naming_the_key(key, value):
    task, s = task_and_settings("mountain_car", "full")
    with pytest.raises(ConfigError) as err:
        run_sarsa(task, {**s, key: value}, 1, 1, 0)
    assert err.value.key == f"agent.settings.{key}"
    assert str(err.value).startswith(f"agent.settings.{key}: ")


def test_settings_messages_and_other_checks():
    task, s = task_and_settings("mountain_car", "full")
    with pytest.raises(ConfigError, match=r"^agent\.settings\.alpha: must be > 0, got -1"):
        run_sarsa(task, {**s, "alpha": -1}, 1, 1, 0)
    with pytest.raises(ConfigError, match=r"^agent\.settings\.lambda_: is required"):
        run_sarsa(task, {k: v for k, v in s.items() if k != "lambda_"}, 1, 1, 0)
    with pytest.raises(ConfigError, match=r"^agent\.settings\.lambda: unknown setting"):
        run_sarsa(task, {**s, "lambda": 0.9}, 1, 1, 0)
    with pytest.raises(ConfigError, match=r"^evaluation\.trials"):
        run_sarsa(task, s, 0, 1, 0)
    with pytest.raises(ConfigError, match=r"^evaluation\.episodes"):
        run_sarsa(task, s, 1, 0, 0)
    with pytest.raises(ConfigError, match=r"^agent\.memory"):
        run_sarsa(task, s, 1, 1, 0, memory=0)
    st = SarsaSettings.from_mapping(MC_PARTIAL)
    assert st.window == 1 and st.window_action and st.step == pytest.approx(0.2 / 20)
    assert SarsaSettings.from_mapping(OmegaConf.create(MC_FULL)).traces == "accumulating"


# --------------------------------------------------------------------------- mountain car


def test_mountain_car_full_state_improves():
    task, s = task_and_settings("mountain_car", "full")
    R, S = run_sarsa(task, s, 4, 200, seed=0)
    assert R[:, -20:].mean() > -400
    assert R[:, -20:].mean() > R[:, :5].mean() + 300
    assert (S <= task.max_steps).all() and (R[S < task.max_steps] == -(S[S < task.max_steps] - 1)).all()


def test_optimistic_start_drives_exploration_on_cart_pole():
    """With +1 per step and gamma = 1, Q = 0 is pessimistic: greedy SARSA repeats one short episode."""
    task, s = task_and_settings("cart_pole", "full")
    greedy = {**s, "epsilon": 0.0, "q_init": 0.0}
    R0, _ = run_sarsa(task, greedy, 1, 40, seed=1)
    R1, _ = run_sarsa(task, {**greedy, "q_init": 1000.0}, 1, 40, seed=1)
    assert len(set(R0[0, 5:].tolist())) == 1  # stuck on one trajectory
    assert R1[0, 20:].mean() > 2 * R0[0, 20:].mean()


def test_exact_index_one_slot_per_tile_and_a_full_table_is_an_error():
    from plasticrl.sarsa.reference import tile_coordinates
    from plasticrl.sarsa.tiles import RNDSEQ, tiles_per_action_exact

    rng = np.random.default_rng(0)
    memory, n_t, n_a, n_f = 8192, 8, 3, 2  # more slots than the 17 x 17 x 8 x 3 tiles of [0, 16]^2
    keys = np.empty((memory, n_f + 2), dtype=np.int64)
    used = np.zeros(memory, dtype=np.bool_)
    key = np.empty(n_f + 2, dtype=np.int64)
    slot_of = {}
    out = np.empty((n_a, n_t), dtype=np.int64)
    for _ in range(300):
        x = rng.uniform(0, 16, n_f)
        assert tiles_per_action_exact(x, n_f, n_a, n_t, memory, RNDSEQ, keys, used, key, out)
        for a in range(n_a):
            for j, c in enumerate(tile_coordinates(list(x), [a], n_t)):
                assert slot_of.setdefault(c, out[a, j]) == out[a, j]  # the same tile, the same slot
    assert len(set(slot_of.values())) == len(slot_of)  # different tiles, different slots
    task, s = task_and_settings("mountain_car", "full")
    with pytest.raises(ConfigError, match="agent.memory: 100 slots are too few"):
        run_sarsa(task, {**s, "index": "exact"}, 2, 2, seed=1, memory=100)
    with pytest.raises(ConfigError, match="agent.settings.index: must be one of"):
        run_sarsa(task, {**s, "index": "iht"}, 1, 1, seed=1)
