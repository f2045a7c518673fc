"""The deep plastic policy (issue 35): hidden layers, random starts, shared or per-layer rules, static controls and Box
actions. Held to the agent-step kernel (the paper's one layer, byte for byte), to a plain numpy step written from the
semantics (plasticrl.oracle.deep), and to its own rollout through PlasticAgent in one's own loop."""

import dataclasses

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium import spaces  # noqa: E402

from plasticrl.api import compose_job  # noqa: E402
from plasticrl.errors import ConfigError  # noqa: E402
from plasticrl.gym.plastic_agent import PlasticAgent  # noqa: E402
from plasticrl.gym.deep import DeepSettings, DeepSimulator, initial_weights  # noqa: E402
from plasticrl.gym.task import GymSimulator, env_seed  # noqa: E402
from plasticrl.jobs.common import make_simulator  # noqa: E402
from plasticrl.jobs.experiment import make_any_task, prepare  # noqa: E402
from plasticrl.kernels.deep import make_layout  # noqa: E402
from plasticrl.kernels.policy import synapse_order  # noqa: E402
from plasticrl.oracle.deep import DeepReference  # noqa: E402


def simulator(*overrides):
    cfg = compose_job(["task=gym", *overrides])
    return make_simulator(cfg, make_any_task(cfg))


def test_one_layer_layout_is_the_papers_synapse_order():
    """Written out by hand for 2 observations and 2 outputs (n_in = 5: obs 0, obs 1, bias, out 0, out 1)."""
    by_hand = {("input", "last"): [0, 5, 1, 6, 3, 8, 4, 9, 2, 7], ("output", "last"): [0, 1, 3, 4, 2, 5, 6, 8, 9, 7],
               ("input", "first"): [2, 7, 0, 5, 1, 6, 3, 8, 4, 9], ("output", "first"): [2, 0, 1, 3, 4, 7, 5, 6, 8, 9]}
    for (major, bias), want in by_hand.items():
        lay = make_layout(2, 2, (), True, major, bias)
        np.testing.assert_array_equal(lay.rows * int(lay.lay[0, 0]) + lay.cols, want)
        np.testing.assert_array_equal(synapse_order(2, 2, major, bias), want)
    lay = make_layout(3, 2, (5, 4), True)
    assert lay.shapes() == [(5, 4), (4, 6), (2, 7)] and lay.n_weights == 5 * 4 + 4 * 6 + 2 * 7
    assert make_layout(3, 2, (5,), False).shapes() == [(5, 4), (2, 6)]


@pytest.mark.parametrize("rule", ["eq3", "abcd_mod", "abcd_synapse", "abcd"])
def test_deep_kernel_without_hidden_layers_is_the_agent_step_kernel(rule):
    """hidden=[]: the deep kernel makes the agent-step kernel's operations in its order (returns, steps, final
    weights and tie logs identical), on a Discrete env with ties (weights start equal)."""
    paper = simulator("task.id=CartPole-v1", f"rule={rule}")
    assert type(paper) is GymSimulator
    d = DeepSettings(share="synapse" if rule == "abcd_synapse" else "all", form=paper.rule.form)
    deep = DeepSimulator(dataclasses.replace(paper.task, deep=d), paper.rule)
    assert deep.n_weights == paper.n_weights
    W = np.random.default_rng(7).normal(0.0, 1.0, (3, paper.n_weights))
    rows = np.repeat(np.arange(3), 2)
    a = paper.run_jobs(W, rows, rows, np.tile(np.arange(2), 3), 6, seed=4)
    b = deep.run_jobs(W, rows, rows, np.tile(np.arange(2), 3), 6, seed=4)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert (a.n_logs != 0).any()  # ties were met and broken alike (-1: more than the log holds)


def _reference_run(form, share, hidden, modulated=False, normalise=False, recurrent=True, steps=30):
    """PlasticAgent (the deep kernel) and the numpy reference on one Box trial of synthetic observations and rewards,
    two episodes; returns both agents' actions and final weights."""
    obs_space = spaces.Box(-2.0, 2.0, (4,))
    act_space = spaces.Box(np.array([-1.0, 0.0, -3.0]), np.array([1.0, 2.0, 3.0]))
    layout = make_layout(4, 3, hidden, recurrent)
    rng = np.random.default_rng(11)
    n = {0: layout.n_weights, 3: 6, 4: 5, 5: 5 * layout.n_weights}[form] * (layout.n_layers if share == "layer" else 1)
    genome = rng.normal(0.0, 0.3 if form else 0.5, n)
    kw = dict(form=form, modulation="reward" if modulated else "none", normalise="max_abs" if normalise else "none")
    agent = PlasticAgent(genome, obs_space, act_space, hidden=hidden, recurrent=recurrent, init="normal" if form else "ones",
                         init_scale=0.5, share=share, seed=5, **kw)
    W0, off = [], 0
    flat = agent.policy_weights
    for no, ni in layout.shapes():
        W0.append(flat[off:off + no * ni].reshape(no, ni))
        off += no * ni
    ref = DeepReference([4, *hidden, 3], W0, genome, form=form, share=share, recurrent=recurrent,
                        box=(act_space.low.astype(float), act_space.high.astype(float)), modulated=modulated, normalise=normalise)
    scale = lambda o: o / 2.0  # noqa: E731  (the Box bounds +-2 onto [-1, 1], task.scale=bounds)
    got, want = [], []
    for episode in range(2):
        o = rng.uniform(-2, 2, 4)
        got.append(agent.step(o, 0.0))
        want.append(ref.begin(scale(o)))
        for t in range(steps):
            o, r = rng.uniform(-2, 2, 4), float(rng.normal())
            got.append(agent.step(o, r))
            want.append(ref.step(scale(o), r))
        r = float(rng.normal())
        agent.end_episode(rng.uniform(-2, 2, 4), r)
        ref.end(r)
    return np.array(got), np.array(want), agent.policy_weights, ref.flat(), np.concatenate([w.reshape(-1) for w in W0])


@pytest.mark.parametrize("form,share,hidden,mod,norm", [
    (3, "all", (5, 4), False, False),
    (3, "layer", (6,), False, False),
    (3, "all", (), False, False),
    (4, "all", (5,), False, True),
    (4, "layer", (5, 3), True, False),
    (5, "synapse", (5,), True, True),
    (0, "all", (5,), False, False),
])
def test_deep_kernel_equals_the_numpy_reference(form, share, hidden, mod, norm):
    got, want, W, W_ref, W0 = _reference_run(form, share, hidden, mod, norm)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(W, W_ref, rtol=1e-9, atol=1e-12)
    if form == 0:
        assert np.array_equal(W, W_ref)  # nothing learnt: the genome itself
    else:
        assert np.abs(W - W0).max() > 1e-3  # the policy learnt within the trial


def test_feed_forward_deep_policy_equals_the_reference():
    got, want, W, W_ref, _ = _reference_run(3, "all", (4,), recurrent=False)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(W, W_ref, rtol=1e-9, atol=1e-12)


def test_plastic_agent_in_ones_own_loop_equals_the_engines_rollout_on_pendulum():
    sim = simulator("task.id=Pendulum-v1", "policy.hidden=[8]", "policy.init=normal", "task.max_steps=60")
    assert type(sim) is DeepSimulator and sim.task.box
    w = np.random.default_rng(3).normal(0.0, 0.3, sim.n_weights)
    ro = sim.run(w[None, :], 2, 3, seed=9, first_trial=1)
    env = gymnasium.make("Pendulum-v1", max_episode_steps=60)
    agent = PlasticAgent(w, env.observation_space, env.action_space, hidden=[8], init="normal", seed=9, trial=1)
    returns = []
    obs, _ = env.reset(seed=env_seed(9, 0, 1))
    for _ in range(3):
        total, r = 0.0, 0.0
        while True:
            a = agent.step(obs, r)
            obs, r, term, trunc, _ = env.step(a)
            total += r
            if term or trunc:
                agent.end_episode(obs, r)
                break
        returns.append(total)
        obs, _ = env.reset()
    np.testing.assert_array_equal(returns, ro.returns[0, 0])  # the rollout's first trial is trial 1
    np.testing.assert_array_equal(agent.policy_weights, ro.final_weights[0, 0])


def test_the_deep_simulator_pickles_and_gives_the_same_numbers(tmp_path):
    """Ray ships the simulator to its workers: a pickled copy runs the same trials to the same numbers."""
    import pickle

    sim = simulator("task.id=Pendulum-v1", "policy.hidden=[4]", "policy.init=uniform", "task.max_steps=30", "rule=abcd_synapse")
    w = np.random.default_rng(1).normal(0.0, 0.1, (2, sim.n_weights))
    a = sim.run(w, 2, 2, seed=3)
    b = pickle.loads(pickle.dumps(sim)).run(w, 2, 2, seed=3)
    np.testing.assert_array_equal(a.returns, b.returns)
    np.testing.assert_array_equal(a.final_weights, b.final_weights)


def test_random_starts_are_the_trials_own_whatever_the_batch():
    d = DeepSettings(hidden=(4,), init="normal", init_scale=0.2)
    n = make_layout(3, 2, (4,)).n_weights
    alone = initial_weights(d, n, None, np.array([0]), np.array([2]), np.array([5]), seed=1)
    batch = initial_weights(d, n, None, np.zeros(3, dtype=int), np.array([0, 2, 2]), np.array([5, 5, 6]), seed=1)
    np.testing.assert_array_equal(alone[0], batch[1])
    assert not np.array_equal(batch[1], batch[2]) and not np.array_equal(batch[0], batch[1])
    big = initial_weights(dataclasses.replace(d, init_scale=0.5), 20000, None, [0], [0], [0], seed=0)[0]
    assert abs(big.std() - 0.5) < 0.02 and abs(big.mean()) < 0.02  # N(0, 0.5^2): 4 standard errors
    uni = initial_weights(dataclasses.replace(d, init="uniform"), 20000, None, [0], [0], [0], seed=0)[0]
    assert uni.min() >= -0.2 and uni.max() < 0.2 and abs(uni.std() - 0.2 / np.sqrt(3)) < 0.005


@pytest.mark.parametrize("overrides,key", [
    (["task=mountain_car", "policy.hidden=[8]"], "policy.hidden"),
    (["task=acrobot", "policy.init=normal"], "policy.init"),
    (["task=cart_pole", "rule=static"], "rule"),
    (["task=mountain_car", "rule.share=layer"], "rule.share"),
])
def test_our_fused_tasks_refuse_the_deep_settings_naming_the_key(overrides, key):
    with pytest.raises(ConfigError) as err:
        prepare(compose_job(overrides))
    assert str(err.value).startswith(key + ":") and "task=gym" in str(err.value)


def test_a_deep_evolve_run_saves_a_rule_the_rule_agent_tests_alike(tmp_path):
    from plasticrl.api import run_config

    run = lambda ov, run_dir: run_config(compose_job(ov), run_dir)  # noqa: E731

    ov = ["task=gym", "task.id=Pendulum-v1", "task.max_steps=40", "policy.hidden=[4]", "policy.init=normal", "rule=eq3",
          "rule.share=layer", "optimizer=openai_es", "optimizer.population=6", "evolution.trials=1", "evolution.generations=2",
          "task.fitness.episodes=2", "task.fitness.last=1", "evaluation.trials=2", "evaluation.episodes=2", "evaluation.last=1",
          "evaluation.progress=false", "threads=1"]
    res = run(["agent=evolve", *ov], run_dir=tmp_path / "evo")
    import json

    rule = json.loads((tmp_path / "evo" / "rule_final.json").read_text())
    assert len(rule["weights"]) == 6 * 2  # one Eq. 3 rule a layer
    again = run(["agent=rule", f"agent.weights={tmp_path / 'evo' / 'rule_final.json'}", ov[0], *ov[1:]], run_dir=tmp_path / "test")
    ours = res.online[res.online["agent"] == "rule_final"]["return"].to_numpy()
    np.testing.assert_array_equal(again.online["return"].to_numpy(), ours)
