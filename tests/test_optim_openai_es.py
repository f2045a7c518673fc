"""optimizer=openai_es (plasticrl.optim.openai_es): centred ranks against a hand-computed example, antithetic
pairs, one update against a hand computation, improvement on a sphere, checkpoints, validation."""

import numpy as np
import pytest

from plasticrl.errors import ConfigError
from plasticrl.optim import OpenAIES, centred_ranks

from .conftest import resumed_and_whole


def neg_sphere(X):
    return -np.sum((X - 0.5) ** 2, axis=1)


def test_centred_ranks_hand_computed():
    # ranks 0..4 of [3, -1, 10, 0, 2] are [3, 0, 4, 1, 2]; / (5 - 1) - 0.5
    np.testing.assert_array_equal(centred_ranks(np.array([3.0, -1.0, 10.0, 0.0, 2.0])), [0.25, -0.5, 0.5, -0.25, 0.0])
    # ties share their mean rank: [1, 1, 5, -inf] -> ranks [1.5, 1.5, 3, 0] / 3 - 0.5
    np.testing.assert_allclose(centred_ranks(np.array([1.0, 1.0, 5.0, -np.inf])), [0.0, 0.0, 0.5, -0.5])
    np.testing.assert_array_equal(centred_ranks(np.full(4, -1000.0)), np.zeros(4))


def test_antithetic_pairs_sum_to_twice_the_mean():
    es = OpenAIES(7, 3, population=10, x0="uniform")
    X = es.ask()
    assert X.shape == (10, 7)
    np.testing.assert_allclose(X[0::2] + X[1::2], np.tile(2 * es.mean, (5, 1)), rtol=0, atol=1e-15)
    assert not np.allclose(X[0], X[2])  # distinct directions per pair
    np.testing.assert_array_equal(es.ask(), X)  # ask is a pure function of the state


@pytest.mark.parametrize("update", ["sgd", "adam"])
def test_one_update_by_hand(update):
    es = OpenAIES(2, 0, population=4, sigma=0.5, learning_rate=0.1, weight_decay=0.0, update=update, sigma_decay=0.9)
    theta, eps = es.mean.copy(), es.eps.copy()
    X = es.ask()
    f = np.array([4.0, 1.0, 2.0, 3.0])  # centred ranks [.5, -.5, -1/6, 1/6], std sqrt(5/36)
    z = np.array([0.5, -0.5, -1 / 6, 1 / 6]) / np.sqrt(5 / 36)
    E = np.array([eps[0], -eps[0], eps[1], -eps[1]])
    np.testing.assert_allclose(X, theta + 0.5 * E)
    g = E.T @ z / (4 * 0.5)
    es.tell(f)
    if update == "sgd":
        expected = theta + 0.1 * g
    else:  # first Adam step: m = 0.1 g, v = 0.001 g^2, a = 0.1 sqrt(0.001) / 0.1, so the step is ~ 0.1 sign(g)
        m, v = 0.1 * g, 0.001 * g * g
        expected = theta + 0.1 * np.sqrt(1 - 0.999) / (1 - 0.9) * m / (np.sqrt(v) + 1e-8)
    np.testing.assert_allclose(es.mean, expected, rtol=1e-12)
    assert es.sigma == pytest.approx(0.45) and es.generation == 1 and es.evaluations == 4
    assert es.best_f == 4.0 and np.array_equal(es.best_x, X[0])


def test_weight_decay_breaks_ties_toward_small_weights():
    es = OpenAIES(3, 1, population=6, weight_decay=0.01)
    X = es.ask()
    z = es.shaped(np.full(6, -1000.0), X)
    np.testing.assert_array_equal(np.argsort(z), np.argsort(-np.mean(X**2, axis=1)))
    assert np.all(OpenAIES(3, 1, population=6, weight_decay=0.0).shaped(np.full(6, -1000.0), X) == 0)


@pytest.mark.parametrize("settings", [{}, dict(update="sgd", learning_rate=0.2, learning_rate_decay=0.995)])
def test_improves_a_sphere(settings):
    es = OpenAIES(8, 4, population=40, **settings)
    start = float(neg_sphere(es.mean[None])[0])
    for _ in range(300):
        es.run_generation(neg_sphere)
    end = float(neg_sphere(es.mean[None])[0])
    assert start < -4 and end > start / 20 and es.best_f > start / 20  # 95% of the squared distance gone


def test_same_seed_same_run_and_checkpoint_roundtrip(tmp_path):
    seeds = iter([[0, 2], [0, 2], [9, 9]])  # the restored one starts from another stream: the state must carry it
    make = lambda: OpenAIES(5, np.random.default_rng(next(seeds)), population=12)  # noqa: E731
    resumed, whole, (gen, evals, *_rest) = resumed_and_whole(make, neg_sphere, 9, 4, tmp_path)
    assert (gen, evals) == (4, 48)
    np.testing.assert_array_equal(resumed.ask(), whole.ask())
    for k, v in whole.state_dict().items():
        if k != "rng_state":
            np.testing.assert_array_equal(resumed.state_dict()[k], v, err_msg=k)


@pytest.mark.parametrize("kwargs, key", [
    (dict(population=7), "optimizer.population"),
    (dict(population=0), "optimizer.population"),
    (dict(sigma=-0.1), "optimizer.sigma"),
    (dict(sigma_decay=1.5), "optimizer.sigma_decay"),
    (dict(update="rmsprop"), "optimizer.update"),
    (dict(learning_rate=0), "optimizer.learning_rate"),
    (dict(adam_beta1=1.0), "optimizer.adam_beta1"),
    (dict(weight_decay=-1), "optimizer.weight_decay"),
    (dict(x0="zeros"), "optimizer.x0"),
    (dict(sigma0=0.5), "optimizer.sigma0"),
])
def test_bad_settings_rejected(kwargs, key):
    with pytest.raises(ConfigError) as err:
        OpenAIES(4, 0, **kwargs)
    assert err.value.key == key and "\n" not in str(err.value)
