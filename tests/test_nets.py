"""Policy and rule kernels against plain-Python loops of the same equations, on random inputs."""

import numpy as np
import pytest

from plasticrl.kernels.policy import policy_forward, select_action, synapse_order
from plasticrl.kernels.rule import rule_input_names, rule_size, sweep_eq1, sweep_eq2, sweep_eq3


def _py_sweep(W, order, inputs_of, w, y, reset_each=False):
    """Reference: for each synapse in order, x = w[:-2].inputs + bias + w_out * y; theta += 8x/(1+|x|)."""
    W = W.copy()
    n_in = W.shape[1]
    for s, flat in enumerate(order):
        j, k = divmod(int(flat), n_in)
        if reset_each:
            y = 0.0
        x = sum(a * b for a, b in zip(w[:-2], inputs_of(s, j, k, W))) + w[-2] + w[-1] * y
        y = 8 * x / (1 + abs(x))
        W[j, k] += y
    return W, y


def test_policy_forward_matches_numpy():
    rng = np.random.default_rng(0)
    for _ in range(20):
        W = rng.normal(size=(3, 6))
        u = rng.normal(size=6)
        net, out = np.zeros(3), np.zeros(3)
        policy_forward(W.reshape(-1), u, net, out)  # flat: W[j * n_in + k]
        np.testing.assert_allclose(net, W @ u, rtol=1e-12)
        np.testing.assert_allclose(out, np.tanh(W @ u), rtol=1e-12)


def test_select_action_argmax_and_uniform_ties():
    rng = np.array([12345], dtype=np.uint64)
    assert select_action(np.array([0.1, 0.5, -2.0]), np.zeros(3), 0, rng) == 1
    assert select_action(np.array([9.0, 0.5, -2.0]), np.array([0.1, 0.5, -2.0]), 1, rng) == 1  # over tanh
    counts = np.zeros(4)
    for _ in range(8000):
        counts[select_action(np.array([1.0, 0.0, 1.0, 1.0]), np.zeros(4), 0, rng)] += 1
    assert counts[1] == 0
    np.testing.assert_allclose(counts[[0, 2, 3]] / 8000, 1 / 3, atol=0.03)


def test_synapse_order_output_major_bias_last():
    # d = 1 observation, 3 outputs: columns [obs, bias, o0, o1, o2]
    order = synapse_order(1, 3)
    assert list(order[:5]) == [0, 2, 3, 4, 1]
    assert sorted(order) == list(range(15))
    assert list(synapse_order(1, 3, bias="first")[:5]) == [1, 0, 2, 3, 4]
    assert list(synapse_order(1, 3, major="input")[:3]) == [0, 5, 10]


def _rows_cols(order, n_in):
    return order // n_in, order % n_in


@pytest.mark.parametrize("reset_each", [False, True])
def test_sweep_eq3_matches_reference(reset_each):
    rng = np.random.default_rng(1)
    d, n = 2, 3
    n_in = d + 1 + n
    order = synapse_order(d, n)
    rows, cols = _rows_cols(order, n_in)
    for _ in range(10):
        W = rng.normal(size=(n, n_in))
        pre, post, w = rng.normal(size=n_in), np.tanh(rng.normal(size=n)), rng.normal(size=6)
        r, y0 = float(rng.normal()), float(rng.normal())
        ref, y_ref = _py_sweep(W, order, lambda s, j, k, Wc: [pre[k], post[j], Wc[j, k], r], w, y0, reset_each)
        Wk = W.copy().reshape(-1)
        y = sweep_eq3(Wk, rows, cols, pre, post, r, w, y0, reset_each)
        np.testing.assert_allclose(Wk.reshape(n, n_in), ref, rtol=1e-12, atol=1e-12)
        assert y == pytest.approx(y_ref, rel=1e-12)
        assert np.all(np.abs(Wk - W.reshape(-1)) < 8)  # each update lies in (-8, 8)


def test_sweep_eq2_matches_reference_and_eq1_window1_is_eq2():
    rng = np.random.default_rng(2)
    d, n = 1, 3
    n_in = d + 1 + n
    order = synapse_order(d, n)
    rows, cols = _rows_cols(order, n_in)
    W = rng.normal(size=(n, n_in))
    pre, pre_n = rng.normal(size=n_in), rng.normal(size=n_in)
    post, post_n = np.tanh(rng.normal(size=n)), np.tanh(rng.normal(size=n))
    w, r = rng.normal(size=8), 0.7
    ref, _ = _py_sweep(W, order, lambda s, j, k, Wc: [pre_n[k], post_n[j], pre[k], post[j], Wc[j, k], r], w, 0.0)
    W2 = W.copy().reshape(-1)
    sweep_eq2(W2, rows, cols, pre_n, post_n, pre, post, r, w, 0.0, False)
    np.testing.assert_allclose(W2.reshape(n, n_in), ref, rtol=1e-12)
    # Eq. 1 with window 1 holds the same inputs in the order pre_n, pre, post_n, post, theta, r
    n_syn = len(order)
    Hpre = pre[cols].reshape(n_syn, 1).copy()
    Hpost = post[rows].reshape(n_syn, 1).copy()
    Htheta = W.reshape(-1)[order].reshape(n_syn, 1).copy()
    w1 = w[[0, 2, 1, 3, 4, 5, 6, 7]]
    W1 = W.copy().reshape(-1)
    sweep_eq1(W1, rows, cols, pre_n, post_n, Hpre.reshape(-1), Hpost.reshape(-1), Htheta.reshape(-1), np.array([r]), w1, 0.0,
              False)
    np.testing.assert_allclose(W1, W2, rtol=1e-12)


def test_sweep_eq1_window3_matches_reference():
    rng = np.random.default_rng(3)
    d, n, m = 2, 3, 3
    n_in = d + 1 + n
    order = synapse_order(d, n)
    rows, cols = _rows_cols(order, n_in)
    n_syn = len(order)
    W = rng.normal(size=(n, n_in))
    pre_n, post_n = rng.normal(size=n_in), np.tanh(rng.normal(size=n))
    Hpre, Hpost, Htheta, Hr = (rng.normal(size=(n_syn, m)), rng.normal(size=(n_syn, m)), rng.normal(size=(n_syn, m)), rng.normal(size=m))
    w = rng.normal(size=rule_size(1, m))
    assert len(w) == 4 * m + 4 == len(rule_input_names(1, m))

    def inputs(s, j, k, Wc):
        return [pre_n[k], *Hpre[s], post_n[j], *Hpost[s], *Htheta[s], *Hr]

    ref, y_ref = _py_sweep(W, order, inputs, w, 0.3)
    Wk = W.copy().reshape(-1)
    y = sweep_eq1(Wk, rows, cols, pre_n, post_n, Hpre.reshape(-1), Hpost.reshape(-1), Htheta.reshape(-1), Hr, w, 0.3, False)
    np.testing.assert_allclose(Wk.reshape(n, n_in), ref, rtol=1e-12)
    assert y == pytest.approx(y_ref)


def test_rule_sizes_follow_the_form():
    assert rule_size(3) == 6 and rule_size(2) == 8 and rule_size(1, 1) == 8 and rule_size(1, 5) == 24
    assert rule_input_names(3) == ["pre", "post", "theta", "r", "bias", "out"]
