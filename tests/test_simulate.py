"""The trial kernel against the plain-Python reference trial; determinism across seeds, threads, chunks."""

import numba
import numpy as np
import pytest

from plasticrl.analysis.paper import TABLE4
from plasticrl.oracle.reference import reference_trial
from plasticrl.kernels.rule import rule_size
from plasticrl.engine.simulate import RuleSettings, Simulator

from .conftest import make_task

PAPER = {name: np.array(w) for name, w in TABLE4.items()}


CASES = [
    ("ns_mountain_car", RuleSettings(), "paper", 8),
    ("acrobot", RuleSettings(order_major="input"), "paper", 3),
    ("acrobot", RuleSettings(state_reset="trial", reset_policy_state=False), "paper", 2),
    ("mountain_car", RuleSettings(form=2), "random", 2),
    ("mountain_car", RuleSettings(form=1, window=3, recurrent_pre="current"), "random", 2),
    ("cart_pole", RuleSettings(), "paper", 3),
    ("cart_pole", RuleSettings(argmax="activation", bias_position="first", state_reset="synapse"), "random", 3),
    ("mountain_car_vp", RuleSettings(state_reset="episode"), "acrobot", 2),
    ("cart_pole", RuleSettings(output="onehot"), "random", 3),
    ("acrobot", RuleSettings(output="winner", recurrent_pre="current"), "paper", 2),
    ("mountain_car", RuleSettings(form=2, output="winner"), "random", 2),
]


@pytest.mark.parametrize("name, rule, weights, episodes", CASES)
def test_kernel_matches_reference_trial(name, rule, weights, episodes):
    task = make_task(name)
    if weights == "paper":
        w = PAPER[name]
    elif weights == "acrobot":
        w = PAPER["acrobot"]
    else:
        w = np.random.default_rng(4).uniform(-1, 1, rule_size(rule.form, rule.window))
    ro = Simulator(task, rule).run(w, 2, episodes, seed=11)
    r_ref, s_ref, W_ref = reference_trial(task, rule, w, episodes, seed=11, individual=0, trial=1)
    np.testing.assert_array_equal(ro.steps[0, 1], s_ref)
    np.testing.assert_array_equal(ro.returns[0, 1], r_ref)
    np.testing.assert_allclose(ro.final_weights[0, 1], W_ref, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("reading", [
    ("task.physics.integrator=1", "task.physics.coriolis_sign=1", "task.physics.angle_limits=1"),
    ("task.physics.integrator=2", "task.physics.coriolis_sign=1", "task.physics.angle_limits=1"),
    ("task.physics.integrator=2",),
])
def test_kernel_matches_reference_trial_under_acrobot_readings(reading):
    task = make_task("acrobot", "partial", *reading)
    ro = Simulator(task).run(PAPER["acrobot"], 1, 3, seed=5)
    r_ref, s_ref, W_ref = reference_trial(task, RuleSettings(), PAPER["acrobot"], 3, seed=5)
    np.testing.assert_array_equal(ro.steps[0, 0], s_ref)
    np.testing.assert_allclose(ro.final_weights[0, 0], W_ref, rtol=1e-9, atol=1e-9)


def test_ns_episodes_terminate_and_vary_with_the_schedule():
    task = make_task("ns_mountain_car")
    output_major = RuleSettings(order_major="output")  # the reading under which Table 4's NS rule reaches the goal
    ro = Simulator(task, output_major).run(PAPER["ns_mountain_car"], 2, 120, seed=0)
    steps = ro.steps[0].mean(0)
    assert steps[:50].max() < 1000  # the published NS rule reaches the goal while p = 0
    assert abs(steps[:50].mean() - steps[50:100].mean()) > 1  # gravity changes at episode 50


def _population(seed=3):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, (6, 6))


def test_results_do_not_depend_on_thread_count():
    sim = Simulator(make_task("acrobot"))
    W = np.vstack([PAPER["acrobot"], _population()])
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = sim.run(W, 3, 4, seed=5)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = sim.run(W, 3, 4, seed=5)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(one.returns, two.returns)
    np.testing.assert_array_equal(one.final_weights, two.final_weights)


def test_chunked_trials_equal_one_call_and_seeds_matter():
    sim = Simulator(make_task("mountain_car"))
    w = PAPER["acrobot"]  # solves mountain car (docs/semantics.md); ties at step 1 differ by seed
    whole = sim.run(w, 6, 3, seed=2)
    parts = [sim.run(w, 3, 3, seed=2, first_trial=f) for f in (0, 3)]
    np.testing.assert_array_equal(whole.returns[0], np.concatenate([p.returns[0] for p in parts]))
    again = sim.run(w, 6, 3, seed=2)
    np.testing.assert_array_equal(whole.returns, again.returns)
    finals = {sim.run(w, 1, 1, seed=s).final_weights.tobytes() for s in range(8)}
    assert len(finals) > 1  # the tie at step 1 is broken by the seed's stream


def test_weights_carry_over_across_episodes_and_restart_per_trial():
    sim = Simulator(make_task("acrobot"))
    w = PAPER["acrobot"]
    a = sim.run(w, 1, 3, seed=0)
    b = sim.run(w, 1, 1, seed=0)
    assert not np.allclose(a.final_weights, b.final_weights)  # 3 episodes of learning vs 1
    assert a.returns[0, 0, 0] == b.returns[0, 0, 0]  # a trial always restarts from weights 1.0


def test_output_layer_readings_closed_form():
    """policy.output: what the rule sees as "post" after the argmax, checked on one hand-computed step."""
    from plasticrl.kernels.policy import OUTPUT_NAMES, output_activation

    for mode, expected in (("tanh", [0.2, -0.5, 0.7]), ("winner", [0.0, 0.0, 0.7]), ("onehot", [0.0, 0.0, 1.0])):
        out = np.array([0.2, -0.5, 0.7])
        output_activation(out, 2, OUTPUT_NAMES[mode])
        np.testing.assert_array_equal(out, expected)
    # one step of mountain car from rest with every weight 1.0: a three-way tie, so the first action is
    # the trial's draw; with a rule that only adds "post" (Eq. 3: w_post = 1, the rest 0, y = 8x/(1+|x|)),
    # the chosen output's synapses grow by 8/(1+1) = 4 under onehot and every other synapse is unchanged.
    w = np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    task_one = make_task("mountain_car", "partial", "task.max_steps=1")
    ro = Simulator(task_one, RuleSettings(output="onehot")).run(w, 1, 1, seed=3)
    W = ro.final_weights[0, 0]
    grown = np.flatnonzero(np.all(W == 5.0, axis=1))
    assert grown.shape == (1,) and np.all(np.delete(W, grown[0], axis=0) == 1.0)


def test_wrong_rule_size_is_rejected():
    from plasticrl.errors import ConfigError

    with pytest.raises(ConfigError, match="agent.weights: a rule of form 3"):
        Simulator(make_task("acrobot")).run(np.zeros(5), 1, 1, 0)
