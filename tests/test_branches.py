"""Branch-exact trials: memoised trials give the very numbers of simulating every trial, and the expected
fitness equals a brute-force weighted mean over the tie-break tree, enumerated independently."""

import math

import numba
import numpy as np
import pytest

import plasticrl.oracle.reference as reference
from plasticrl.engine.branches import expected_returns
from plasticrl.analysis.paper import TABLE4
from plasticrl.kernels.rule import RuleSettings, rule_size
from plasticrl.engine.simulate import Simulator

from .conftest import make_task, some_slow

GRID = [  # task, observability, rule settings: every task, form, output layer, both observabilities
    ("mountain_car", "partial", RuleSettings()),
    ("mountain_car", "full", RuleSettings(form=2, output="onehot")),
    ("acrobot", "partial", RuleSettings(output="winner")),
    ("acrobot", "full", RuleSettings(form=1, window=2)),
    ("cart_pole", "partial", RuleSettings(output="onehot", state_reset="episode")),
    ("ns_mountain_car", "partial", RuleSettings(order_major="input")),
    ("mountain_car_vp", "full", RuleSettings(form=2, recurrent_pre="current")),
]


def _rules(rule, task_name, n=4):
    W = np.random.default_rng(3).uniform(-1, 1, (n, rule_size(rule.form, rule.window)))
    if rule.form == 3 and task_name in TABLE4:
        W[0] = TABLE4[task_name]
    return W


@pytest.mark.parametrize("name, obs, rule", some_slow(GRID, fast=(0, 5)))  # the rest: -m slow
def test_memo_gives_the_same_tables_as_simulating_every_trial(name, obs, rule):
    task = make_task(name, obs, "task.max_steps=300")
    W = _rules(rule, name)
    on = Simulator(task, rule, memo=True).run(W, 12, 6, seed=21)
    off = Simulator(task, rule, memo=False).run(W, 12, 6, seed=21)
    for a, b in zip(on[:3], off[:3]):
        assert a.tobytes() == b.tobytes()
    np.testing.assert_array_equal(on.branches, off.branches)
    assert on.simulated < off.simulated == 12 * 4  # copies did happen


def test_a_rule_with_later_ties_is_still_identical_and_is_counted_right():
    # a random acrobot rule whose trials meet ties late (under output-major order): every trial its own branch
    task = make_task("acrobot", "partial", "task.max_steps=500")
    W = np.random.default_rng(1).uniform(-1, 1, (5, 6))[1:2]
    rule = RuleSettings(order_major="output")
    on = Simulator(task, rule, memo=True).run(W, 30, 30, seed=3)
    off = Simulator(task, rule, memo=False).run(W, 30, 30, seed=3)
    for a, b in zip(on[:3], off[:3]):
        assert a.tobytes() == b.tobytes()
    distinct = {off.returns[0, k].tobytes() + off.steps[0, k].tobytes() for k in range(30)}
    assert on.branches[0] == off.branches[0] >= len(distinct) >= 20


def test_memo_is_the_same_whatever_the_threads():
    task = make_task("acrobot", "partial", "task.max_steps=300")
    W = _rules(RuleSettings(), "acrobot", 5)
    got = []
    for n in (1, 2):
        numba.set_num_threads(n)
        got.append(Simulator(task).run(W, 9, 5, seed=2))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    for a, b in zip(got[0][:4], got[1][:4]):
        np.testing.assert_array_equal(a, b)


def brute_force_expectation(task, rule, w, episodes):
    """The tie-break tree walked depth first with the plain-Python reference trial, each tie's choice
    forced: ``(sum over leaves of probability x returns, number of leaves)``."""
    leaves = []

    def walk(prefix):
        met = []

        def forced(rng, n):
            c = prefix[len(met)] if len(met) < len(prefix) else 0
            met.append((n, c))
            return c

        saved = reference._randint_kernel
        reference._randint_kernel = forced
        try:
            r, _, _ = reference.reference_trial(task, rule, w, episodes, seed=0)
        finally:
            reference._randint_kernel = saved
        leaves.append((math.prod(1.0 / n for n, _ in met), r))
        for q in range(len(prefix), len(met)):
            for c in range(1, met[q][0]):
                walk([ch for _, ch in met[:q]] + [c])

    walk([])
    return sum(p * r for p, r in leaves), len(leaves)


@pytest.mark.parametrize("name, rule, weights", [
    ("mountain_car", RuleSettings(), "paper"),
    ("acrobot", RuleSettings(), "paper"),
    ("cart_pole", RuleSettings(output="onehot"), "random"),
    ("acrobot", RuleSettings(form=2, output="winner"), "random"),
])
def test_expected_returns_equal_a_brute_force_weighted_mean(name, rule, weights):
    task = make_task(name, "partial", "task.max_steps=120")
    w = np.array(TABLE4[name]) if weights == "paper" else np.random.default_rng(8).uniform(-1, 1, rule_size(rule.form))
    sim = Simulator(task, rule)
    ours = expected_returns(sim.run_jobs, sim.max_ties, w[None, :], 4, seed=0, max_branches=10_000)
    want, n_leaves = brute_force_expectation(task, rule, w, 4)
    assert not ours.capped[0] and ours.branches[0] == n_leaves > 1
    np.testing.assert_allclose(ours.returns[0], want, rtol=1e-12, atol=1e-9)
    assert math.isclose(sum(p for p, _, _ in ours.leaves[0]), 1.0, rel_tol=1e-12)


def test_expected_returns_past_the_cap_say_so_and_stay_close():
    task = make_task("acrobot", "partial", "task.max_steps=500")
    W = np.random.default_rng(1).uniform(-1, 1, (5, 6))[1:2]  # the rule with later ties
    sim = Simulator(task, RuleSettings(order_major="output"))  # the reading under which its ties come late
    ex = expected_returns(sim.run_jobs, sim.max_ties, W, 30, seed=3, max_branches=8, fallback_trials=40)
    assert ex.capped[0] and ex.branches[0] == 8
    sampled = sim.run(W, 200, 30, seed=11).returns[0, :, -3:].mean()
    assert abs(ex.returns[0, -3:].mean() - sampled) < 0.1 * abs(sampled)


def test_memo_plan_takes_the_job_runner_it_is_given():
    """memo_plan calls the runner it is handed (no climb back up into Simulator), once per wave, and its plan
    gives the numbers of simulating every trial."""
    from plasticrl.engine.branches import memo_plan

    task = make_task("mountain_car", "partial", "task.max_steps=300")
    sim = Simulator(task, RuleSettings(), memo=False)
    W = _rules(RuleSettings(), "mountain_car")
    waves = []

    def runner(*args, **kw):
        waves.append(len(args[1]))
        return sim.run_jobs(*args, **kw)

    jobs, source, branches, simulated = memo_plan(runner, sim.max_ties, W, 8, 4, 5, 0, 0)
    assert len(waves) >= 1 and sum(waves) == simulated == len(jobs.returns) < W.shape[0] * 8
    every = sim.run(W, 8, 4, seed=5)
    assert jobs.returns[source.reshape(-1)].reshape(every.returns.shape).tobytes() == every.returns.tobytes()


def test_expected_returns_takes_the_job_runner_it_is_given():
    """expected_returns, like memo_plan, calls only the runner it is handed: once per level of the tie tree."""
    task = make_task("mountain_car", "partial", "task.max_steps=120")
    sim = Simulator(task, RuleSettings())
    w = np.array(TABLE4["mountain_car"])[None, :]
    calls = []

    def runner(*args, **kw):
        calls.append(len(args[1]))
        return sim.run_jobs(*args, **kw)

    ex = expected_returns(runner, sim.max_ties, w, 4, seed=0, max_branches=10_000)
    assert len(calls) >= 2 and sum(calls) == ex.branches[0]  # the first level, then one job per further leaf
    again = expected_returns(sim.run_jobs, sim.max_ties, w, 4, seed=0, max_branches=10_000)
    assert again.returns.tobytes() == ex.returns.tobytes()
