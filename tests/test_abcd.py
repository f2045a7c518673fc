"""The ABCD rules (issue 22: rule=abcd, abcd_mod, abcd_synapse) against the plain-Python reference and closed
forms, on both kernels (scalar and lanes); their genome's length through the optimisers, rule files and the API.

Compile budget: one scalar and one lanes compile per KernelSpec (forms 4 and 5 under two readings).
"""

import json

import numpy as np
import pytest

import plasticrl
from plasticrl.errors import ConfigError
from plasticrl.oracle.reference import _abcd_change, reference_trial
from plasticrl.kernels.rule import RuleSettings
from plasticrl.engine.simulate import Simulator

from .conftest import compose_cfg, some_slow

ABCD = RuleSettings(form=4, normalise="max_abs", output="winner")
MOD = RuleSettings(form=4, modulation="reward", normalise="max_abs", output="winner")
SYN = RuleSettings(form=5, modulation="reward", normalise="max_abs")
SYN_RAW = RuleSettings(form=5, normalise="none", output="onehot", recurrent_pre="current", argmax="activation")

CASES = [
    ("mountain_car", ABCD, 3),
    ("acrobot", MOD, 2),
    ("mountain_car", SYN, 3),
    ("acrobot", SYN, 2),
    ("cart_pole", SYN_RAW, 3),
    ("ns_mountain_car", MOD, 4),
]


def _weights(sim: Simulator, seed: int, n: int = 1) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (n, sim.n_weights))


@pytest.mark.parametrize("name, rule, episodes", some_slow(CASES, fast=(0, 5)))  # the rest: -m slow
def test_abcd_kernels_match_the_reference(name, rule, episodes):
    """Scalar and lanes kernels against :func:`reference_abcd_trial`: steps and returns exactly, weights to 1e-9
    (the reference's matrix products sum in another order); lanes byte-identical to scalar."""
    task = plasticrl.make_task(name, max_steps=300) if name != "ns_mountain_car" else plasticrl.make_task(name)
    results = {}
    for kernel in ("scalar", "lanes"):
        sim = Simulator(task, rule, memo=False, kernel=kernel)
        W = _weights(sim, 7, 9)  # 9 rules x 2 trials: more jobs than lanes
        results[kernel] = sim.run(W, 2, episodes, seed=13)
    for i in (0, 4, 8):
        r_ref, s_ref, W_ref = reference_trial(task, rule, W[i], episodes, seed=13, individual=i, trial=1)
        ro = results["scalar"]
        np.testing.assert_array_equal(ro.steps[i, 1], s_ref)
        np.testing.assert_array_equal(ro.returns[i, 1], r_ref)
        np.testing.assert_allclose(ro.final_weights[i, 1], W_ref, rtol=1e-9, atol=1e-9)
    a, b = results["scalar"], results["lanes"]
    assert a.returns.tobytes() == b.returns.tobytes() and a.steps.tobytes() == b.steps.tobytes()
    assert a.final_weights.tobytes() == b.final_weights.tobytes()
    if rule.normalise == "max_abs":  # every step ends with max |W| = 1
        np.testing.assert_allclose(np.abs(a.final_weights).max(axis=(2, 3)), 1.0, rtol=0, atol=1e-15)


def test_abcd_change_closed_forms():
    """The reference's update against the rule written out by hand for one synapse."""
    pre, post = np.array([0.5, -1.0, 1.0]), np.array([0.25, -0.5])
    A, B, C, eta, D = 0.3, -0.7, 1.1, 0.5, -0.2
    coef = np.broadcast_to(np.array([A, B, C, eta, D]), (2, 3, 5))
    dW = _abcd_change(RuleSettings(form=4), coef, pre, post, rs=-1.0)
    assert dW[1, 0] == pytest.approx(eta * (A * 0.5 * -0.5 + B * 0.5 + C * -0.5 + D))
    mod = _abcd_change(RuleSettings(form=4, modulation="reward"), coef, pre, post, rs=-0.5)
    np.testing.assert_allclose(mod, -0.5 * dW)
    assert not _abcd_change(RuleSettings(form=4, modulation="reward"), coef, pre, post, rs=0.0).any()


def test_one_step_of_the_kernel_by_hand():
    """A 1-step trial: the final weights are 1 + the closed form. Every output ties at the first step (all weights
    1.0); the winner's post is 1 (policy.output=onehot), the others' 0."""
    task = plasticrl.make_task("mountain_car", max_steps=1)
    rule = RuleSettings(form=4, normalise="none", output="onehot")
    A, B, C, eta, D = 0.3, -0.7, 1.1, 0.5, -0.2
    ro = Simulator(task, rule, memo=False, kernel="scalar").run(np.array([A, B, C, eta, D]), 1, 1, seed=0)
    obs = (-np.pi / 6 - task.obs_center[0]) / task.obs_half[0]  # the start position, scaled
    pre = np.array([obs, 1.0, 0.0, 0.0, 0.0])  # [position, bias, o_{t-1} = 0, 0, 0]
    expect = {q: 1 + eta * (A * pre * q + B * pre + C * q + D) for q in (0.0, 1.0)}
    W1 = ro.final_weights[0, 0]
    winners = [j for j in range(3) if np.allclose(W1[j], expect[1.0], rtol=1e-15, atol=0)]
    assert len(winners) == 1
    for j in range(3):
        np.testing.assert_allclose(W1[j], expect[1.0 if j == winners[0] else 0.0], rtol=1e-15, atol=0)


def test_shared_abcd_under_tanh_cannot_break_the_tie():
    """All weights start at 1.0: under policy.output=tanh every output row gets the same change, forever, so every
    action is a tie (the warning's claim); a per-synapse rule breaks it."""
    task = plasticrl.make_task("mountain_car", max_steps=200)
    shared = RuleSettings(form=4, normalise="max_abs")
    with pytest.warns(UserWarning, match="identical"):
        sim = Simulator(task, shared, memo=False, kernel="scalar", max_ties=400)
    w = _weights(sim, 2)
    jobs = sim.run_jobs(w, [0], [0], [0], 1, 3)
    assert jobs.n_logs[0] == -1 or jobs.n_logs[0] == jobs.steps[0, 0]  # a tie at every step
    final = jobs.final[0].reshape(3, -1)
    assert (final == final[0]).all()
    per = Simulator(task, RuleSettings(form=5, normalise="max_abs"), memo=False, kernel="scalar", max_ties=400)
    final5 = per.run_jobs(_weights(per, 2), [0], [0], [0], 1, 3).final[0].reshape(3, -1)
    assert not (final5 == final5[0]).all()


def test_genome_lengths_and_refusals():
    mc, ac = plasticrl.make_task("mountain_car"), plasticrl.make_task("acrobot")
    assert Simulator(mc, ABCD).n_weights == 5
    assert Simulator(mc, SYN).n_weights == 5 * 15 and Simulator(ac, SYN).n_weights == 5 * 18
    with pytest.raises(ConfigError, match="depends on"):
        SYN.n_weights  # noqa: B018
    with pytest.raises(ConfigError, match="rule.update"):
        RuleSettings(form=4, update="sync", state_reset="episode")
    with pytest.raises(ConfigError, match="rule.modulation"):
        RuleSettings(form=3, modulation="reward")
    with pytest.raises(ConfigError, match="rule.normalise"):
        RuleSettings(form=4, normalise="l2")
    with pytest.raises(ConfigError, match="agent.weights"):
        Simulator(mc, SYN).run(np.zeros((1, 5 * 18)), 1, 1, 0)


def test_rule_groups_compose():
    for name, form, mod, norm in (("abcd", 4, "none", "max_abs"), ("abcd_mod", 4, "reward", "max_abs"),
                                  ("abcd_synapse", 5, "reward", "max_abs")):
        cfg = compose_cfg(f"rule={name}")
        assert (cfg.rule.form, cfg.rule.modulation, cfg.rule.normalise) == (form, mod, norm)
    assert "modulation" not in compose_cfg("rule=eq3").rule  # Eq. 3's config (and its runs' ids) unchanged


@pytest.mark.parametrize("optimizer", ["cosyne", "cmaes", "openai_es"])
def test_evolve_abcd_synapse_end_to_end(tmp_path, optimizer):
    """The per-synapse genome through each optimiser, the checkpoint, rule_final.json and the testing phase."""
    run = plasticrl.evolve("mountain_car", optimizer=optimizer, rule="abcd_synapse", trials=1, generations=2,
                           optimizer__population=8, evaluation__trials=2, evaluation__episodes=3, progress=False,
                           run_dir=tmp_path, task__max_steps=100, evaluation__kernel="scalar")
    assert run.rules["rule_final"].shape == (75,)
    body = json.loads((tmp_path / "rule_final.json").read_text())
    assert body["form"] == 5 and len(body["weights"]) == 75 and body["names"][:2] == ["s0.A", "s0.B"]
    df = plasticrl.test_rule(str(tmp_path / "rule_final.json"), "mountain_car", trials=2, episodes=3, progress=False,
                             rule="abcd_synapse", task__max_steps=100)
    np.testing.assert_array_equal(df[df.trial == 0]["return"].to_numpy(),
                                  run.online[(run.online.agent == "rule_final") & (run.online.trial == 0)]["return"].to_numpy())
    with pytest.raises(ConfigError, match="agent.weights"):  # a mountain car genome on acrobot (18 synapses)
        plasticrl.test_rule(str(tmp_path / "rule_final.json"), "acrobot", trials=1, episodes=1, progress=False,
                            rule="abcd_synapse")


def test_one_rule_across_tasks_refuses_a_per_synapse_genome(tmp_path):
    """agent=general (one rule for several tasks) and a rule file tested on other tasks: one-line errors."""
    from plasticrl.jobs.experiment import prepare
    from plasticrl.runtime.io import load_rule, save_rule

    with pytest.raises(ConfigError, match="one task at a time"):
        prepare(compose_cfg("+experiment=general", "rule=abcd_synapse", "policy.output=winner"))
    save_rule(tmp_path / "r.json", np.zeros(75), 5, 1, n_synapses=15)
    with pytest.raises(ConfigError, match="tested on that task only"):
        load_rule(str(tmp_path / "r.json"), 5, 1)
    with pytest.raises(ConfigError, match="needs 90 on a policy of 18 synapses"):
        load_rule(str(tmp_path / "r.json"), 5, 1, n_synapses=18)
    assert load_rule(str(tmp_path / "r.json"), 5, 1, n_synapses=15).shape == (75,)
