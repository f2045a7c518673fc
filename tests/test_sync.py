"""Synchronous rules (``rule.update=sync``, Section 5's z^-n; docs/sync.md): order invariance, the kernel
against an independent plain-Python reference for every form, the first-step symmetry, thread counts,
bad settings.

Compile count: each KernelSpec combination is its own kernel (~3-10 s, cached on disk afterwards); this
file uses six: (mountain car, Eq. 3, episode, onehot), (acrobot, Eq. 2, trial, winner), (cart pole, Eq. 1,
episode, onehot), (mountain car, Eq. 3, synapse, onehot) sync and async, (mountain car, Eq. 3, episode,
tanh).
"""

import subprocess
import sys
import warnings

import numba
import numpy as np
import pytest

from plasticrl.jobs.common import rule_settings
from plasticrl.errors import ConfigError
from plasticrl.analysis.paper import TABLE4
from plasticrl.oracle.reference import reference_sync_trial, reference_trial
from plasticrl.kernels.rule import SYNC_TANH_WARNING, squash, sync_eq1, sync_eq2, sync_eq3, sync_push_history
from plasticrl.engine.simulate import RuleSettings, Simulator

from .conftest import compose_cfg, make_task

SYNC = dict(update="sync", state_reset="episode", output="onehot")
#: (task, task overrides, rule settings, episodes): one compiled kernel each. Episodes are capped where the
#: reference (numpy dot products, another summation order) could part from the kernel by rounding alone: a
#: 1e-16 difference in the weights decides, after ~900 acrobot steps, whether a swing reaches the goal, and
#: some rules are chaotic (one ulp of a rule weight: 1e-10 after 300 acrobot steps, 10 after 900; here 2e-11).
FORMS = {
    3: ("mountain_car", (), RuleSettings(**SYNC), 3),
    2: ("acrobot", ("task.max_steps=100",), RuleSettings(form=2, update="sync", state_reset="trial", output="winner"), 2),
    1: ("cart_pole", ("task.max_steps=400",), RuleSettings(form=1, window=2, recurrent_pre="current", **SYNC), 3),
}


def _rules(rule, n=5, seed=4):
    return np.random.default_rng(seed).uniform(-1, 1, (n, rule.n_weights))


def _same(a, b):
    """Byte-identical Rollouts (returns, steps, final weights)."""
    return all(x.tobytes() == y.tobytes() for x, y in ((a.returns, b.returns), (a.steps, b.steps), (a.final_weights, b.final_weights)))


# -- the sweeps against the definition --------------------------------------------------------------------------------


def _snapshot_update(W, Y, inputs_of, w, recur):
    """Every synapse from the same snapshot: x = w[:-2].inputs + bias + w_out * Y (0 without recurrence)."""
    theta = W.copy()
    new = np.zeros_like(W)
    for j in range(W.shape[0]):
        for k in range(W.shape[1]):
            x = sum(a * b for a, b in zip(w[:-2], inputs_of(j, k, theta))) + w[-2] + w[-1] * (Y[j, k] if recur else 0.0)
            new[j, k] = 8 * x / (1 + abs(x))
    return theta + new, (new if recur else Y.copy())


@pytest.mark.parametrize("recur", [True, False])
def test_sync_sweeps_follow_the_definition(recur):
    rng = np.random.default_rng(7)
    n, n_in, m = 3, 6, 3
    for _ in range(5):
        W, Y = rng.normal(size=(n, n_in)), rng.normal(size=(n, n_in))
        pre, pre_n, post, post_n = rng.normal(size=n_in), rng.normal(size=n_in), rng.normal(size=n), rng.normal(size=n)
        r = float(rng.normal())
        # Eq. 3
        w = rng.normal(size=6)
        ref_W, ref_Y = _snapshot_update(W, Y, lambda j, k, th: [pre[k], post[j], th[j, k], r], w, recur)
        Wk, Yk = W.copy(), Y.copy()
        sync_eq3(Wk.reshape(-1), Yk.reshape(-1), pre, post, r, w, recur)  # flat views
        np.testing.assert_allclose(Wk, ref_W, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(Yk, ref_Y, rtol=1e-12, atol=1e-12)
        # Eq. 2
        w = rng.normal(size=8)
        ref_W, ref_Y = _snapshot_update(W, Y, lambda j, k, th: [pre_n[k], post_n[j], pre[k], post[j], th[j, k], r], w, recur)
        Wk, Yk = W.copy(), Y.copy()
        sync_eq2(Wk.reshape(-1), Yk.reshape(-1), pre_n, post_n, pre, post, r, w, recur)
        np.testing.assert_allclose(Wk, ref_W, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(Yk, ref_Y, rtol=1e-12, atol=1e-12)
        # Eq. 1, window m: histories of two earlier steps, then push time t
        w = rng.normal(size=4 * m + 4)
        Gpre, Gpost, Gtheta, Hr = rng.normal(size=(m, n_in)), rng.normal(size=(m, n)), rng.normal(size=(m, n, n_in)), rng.normal(size=m)
        old = Gpre.copy(), Gpost.copy(), Gtheta.copy(), Hr.copy()
        sync_push_history(Gpre.reshape(-1), Gpost.reshape(-1), Gtheta.reshape(-1), Hr, pre, post, W.reshape(-1), r)
        np.testing.assert_array_equal(Gtheta[0], W)
        np.testing.assert_array_equal(Gtheta[1:], old[2][:-1])
        np.testing.assert_array_equal(Hr, np.r_[r, old[3][:-1]])

        def inputs1(j, k, th):
            return [pre_n[k], *Gpre[:, k], post_n[j], *Gpost[:, j], *Gtheta[:, j, k], *Hr]

        ref_W, ref_Y = _snapshot_update(W, Y, inputs1, w, recur)
        Wk, Yk = W.copy(), Y.copy()
        sync_eq1(Wk.reshape(-1), Yk.reshape(-1), np.zeros(n_in), pre_n, post_n, Gpre.reshape(-1), Gpost.reshape(-1),
                 Gtheta.reshape(-1), Hr, w, recur)
        np.testing.assert_allclose(Wk, ref_W, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(Yk, ref_Y, rtol=1e-12, atol=1e-12)
    assert squash(1.0) == 4.0


# -- whole trials -----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("form", [3, 2, 1])
def test_sync_kernel_matches_reference(form):
    name, over, rule, episodes = FORMS[form]
    task = make_task(name, "partial", *over)
    for i, w in enumerate(_rules(rule, 2, seed=form)):
        ro = Simulator(task, rule).run(w, 2, episodes, seed=11, first_rule=i)
        r_ref, s_ref, W_ref = reference_sync_trial(task, rule, w, episodes, seed=11, individual=i, trial=1)
        np.testing.assert_array_equal(ro.steps[0, 1], s_ref)
        np.testing.assert_array_equal(ro.returns[0, 1], r_ref)
        np.testing.assert_allclose(ro.final_weights[0, 1], W_ref, rtol=1e-9, atol=1e-9)
    assert reference_trial(task, rule, w, 1, seed=11)[1].tolist() == reference_sync_trial(task, rule, w, 1, seed=11)[1].tolist()


@pytest.mark.parametrize("form", [3, 2, 1])
def test_sync_is_exactly_order_invariant(form):
    name, over, rule, episodes = FORMS[form]
    task = make_task(name, "partial", *over)
    W = _rules(rule, 4, seed=10 + form)
    base = Simulator(task, rule).run(W, 3, episodes, seed=2)
    for order in ("output", "input"):
        for bias in ("last", "first"):
            other = RuleSettings(**{**rule.__dict__, "order_major": order, "bias_position": bias})
            assert _same(base, Simulator(task, other).run(W, 3, episodes, seed=2)), (order, bias)


def test_async_depends_on_the_order_sync_does_not():
    """The contrast: the paper's asynchronous rule changes with the order."""
    task = make_task("mountain_car")
    W = np.vstack([TABLE4["acrobot"], _rules(RuleSettings(), 3)])
    a = Simulator(task, RuleSettings(order_major="output")).run(W, 2, 2, seed=3)
    b = Simulator(task, RuleSettings(order_major="input")).run(W, 2, 2, seed=3)
    assert not _same(a, b)


def test_sync_without_recurrence_is_the_async_rule_with_synapse_reset():
    """``state_reset=synapse``: no recurrent connection, so the update is order-free either way, and the
    dense sync sweep gives exactly the async sweep's numbers."""
    task = make_task("mountain_car")
    sync = RuleSettings(update="sync", state_reset="synapse", output="onehot")
    W = np.vstack([TABLE4["mountain_car"], _rules(sync, 4, seed=5)])
    s = Simulator(task, sync).run(W, 3, 3, seed=9)
    a = Simulator(task, RuleSettings(state_reset="synapse", output="onehot")).run(W, 3, 3, seed=9)
    assert _same(s, a)
    r_ref, s_ref, W_ref = reference_sync_trial(task, sync, W[1], 3, seed=9, individual=1, trial=2)
    np.testing.assert_array_equal(s.steps[1, 2], s_ref)
    np.testing.assert_allclose(s.final_weights[1, 2], W_ref, rtol=1e-9, atol=1e-9)


def test_sync_results_do_not_depend_on_thread_count():
    # the synchronous rule of tests/test_lanes.py's "mc_sync3" (21 jobs: the lane kernel), whose kernel that file compiles
    rule = RuleSettings(update="sync", state_reset="trial", output="winner", recurrent_pre="current")
    sim = Simulator(make_task("mountain_car", "partial"), rule)
    W = _rules(rule, 7, seed=3)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = sim.run(W, 3, 4, seed=5)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = sim.run(W, 3, 4, seed=5)
    finally:
        numba.set_num_threads(before)
    assert _same(one, two)


# -- symmetry: every weight starts at 1.0 ------------------------------------------------------------------------------


def test_sync_with_tanh_outputs_keeps_the_first_step_tie_forever_and_warns():
    """A synchronous rule gives every row of W the same inputs while the outputs carry the same tanh: the
    rows stay identical and every step is an n-way tie (a coin-flip policy, whatever the rule). The
    settings warn, naming the fix; with ``policy.output=onehot`` the winner's row moves away at step 1."""
    task = make_task("mountain_car", "partial", "task.max_steps=40")
    with pytest.warns(UserWarning, match="add policy.output=onehot"):
        tanh = RuleSettings(update="sync", state_reset="episode")
    assert "policy.output=onehot" in SYNC_TANH_WARNING and "\n" not in SYNC_TANH_WARNING
    W = np.vstack([TABLE4["mountain_car"], _rules(tanh, 3, seed=8)])
    rows, zeros = np.arange(len(W)), np.zeros(len(W), dtype=np.int64)
    sim = Simulator(task, tanh, max_ties=128)
    jobs = sim.run_jobs(W, rows, rows, zeros, 2, seed=1)
    assert (jobs.n_logs == 80).all()  # 2 episodes x 40 steps: a tie at every step
    assert (jobs.logs[:, :80, 1] == task.n_actions).all()  # ... among all three outputs
    final = jobs.final.reshape(len(W), task.n_actions, -1)
    assert (final == final[:, :1, :]).all()  # identical rows
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # onehot: no warning
        onehot = RuleSettings(**SYNC)
    jobs = Simulator(task, onehot, max_ties=128).run_jobs(W, rows, rows, zeros, 2, seed=1)
    final = jobs.final.reshape(len(W), task.n_actions, -1)
    assert (jobs.logs[:, 0, 0] == 0).all() and (jobs.n_logs < 80).all()  # the first step ties; later steps need not
    assert not (final == final[:, :1, :]).all(axis=(1, 2)).any()


# -- settings ----------------------------------------------------------------------------------------------------------


def test_bad_update_and_meaningless_reset_are_one_line_config_errors():
    with pytest.raises(ConfigError, match=r"^rule\.update: must be one of \['async', 'sync'\], got 'parallel'$"):
        RuleSettings(update="parallel")
    with pytest.raises(ConfigError, match=r"^rule\.state_reset: 'step' means nothing under rule\.update=sync") as err:
        RuleSettings(update="sync", state_reset="step", output="onehot")
    assert "\n" not in str(err.value) and "synapse (no recurrent connection), episode or trial" in str(err.value)
    for reset in ("synapse", "episode", "trial"):
        assert RuleSettings(update="sync", state_reset=reset, output="onehot").update == "sync"
    assert RuleSettings().update == "async"


def test_config_key_and_inheritance():
    for group in ("eq3", "eq2", "eq1"):
        cfg = compose_cfg(f"rule={group}")
        assert cfg.rule["update"] == "async" and rule_settings(cfg).update == "async"  # (.update is DictConfig.update)
    cfg = compose_cfg("rule=eq2", "rule.update=sync", "rule.state_reset=trial", "policy.output=onehot")
    assert rule_settings(cfg) == RuleSettings(form=2, update="sync", state_reset="trial", output="onehot")
    with pytest.raises(ConfigError, match=r"^rule\.state_reset: 'step' means nothing"):
        rule_settings(compose_cfg("rule.update=sync", "policy.output=onehot"))
    with pytest.raises(ConfigError, match=r"^rule\.update:"):
        rule_settings(compose_cfg("rule.update=true"))


def test_cli_reports_the_meaningless_reset_on_one_line(tmp_path, cli_env):
    cmd = [sys.executable, "-c", "from plasticrl.cli import main; main()", "rule.update=sync", "policy.output=onehot",
           f"hydra.run.dir={tmp_path / 'run'}"]
    res = subprocess.run(cmd, capture_output=True, text=True, env=cli_env, timeout=600)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("plasticrl: error: rule.state_reset: 'step' means nothing under rule.update=sync")
    assert not (tmp_path / "run").exists()
