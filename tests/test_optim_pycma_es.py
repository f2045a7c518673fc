"""optimizer=cmaes (plasticrl.optim.pycma_es): the wrapper drives pycma exactly as pycma driven directly, solves
closed-form problems (maximising their negative), leaves numpy's global RNG alone, and resumes from a checkpoint of
plain data (a replay) with the same candidates as an uninterrupted run."""

import sys

import numpy as np
import pytest

from plasticrl.errors import ConfigError
from plasticrl.optim import CMAES

from .conftest import resumed_and_whole

cma = pytest.importorskip("cma")

SHIFT = np.array([0.3, -0.7, 0.5, 0.1, -0.2, 0.9])


def neg_sphere(X):
    return -np.sum((X - SHIFT[: X.shape[1]]) ** 2, axis=1)


def neg_rosenbrock(X):
    return -np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2, axis=1)


def test_same_candidates_as_pycma_driven_directly():
    es = CMAES(6, np.random.default_rng(5), population=9, sigma0=0.4, x0="uniform")
    ours = []
    for _ in range(12):
        X = es.ask()
        ours.append(X)
        es.tell(neg_sphere(X))
    direct = cma.CMAEvolutionStrategy(es.x0, 0.4, {"seed": es.seed, "popsize": 9, "verbose": -9, "verb_log": 0})
    for X in ours:
        Y = np.array(direct.ask())
        np.testing.assert_array_equal(X, Y)
        direct.tell(list(Y), list(-neg_sphere(Y)))  # pycma minimises: the wrapper's one negation
    np.testing.assert_array_equal(es.mean, direct.mean)
    assert es.sigma == direct.sigma and es.population == 9 and es.evaluations == 12 * 9


def test_global_rng_left_alone_and_no_influence():
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    es = CMAES(4, 7)
    X1 = [es.ask()]
    es.tell(neg_sphere(X1[0]))
    X1.append(es.ask())
    np.testing.assert_array_equal(np.random.get_state()[1], before)  # the caller's stream is untouched
    other = CMAES(4, 7)
    np.random.rand(1000)  # the caller draws from the global RNG between pycma calls
    X2 = [other.ask()]
    np.random.rand(17)
    other.tell(neg_sphere(X2[0]))
    X2.append(other.ask())
    for a, b in zip(X1, X2):
        np.testing.assert_array_equal(a, b)


def test_ask_twice_same_and_defaults():
    es = CMAES(10, 0)
    assert es.population == 4 + int(3 * np.log(10))  # population null: pycma's default
    np.testing.assert_array_equal(es.x0, np.zeros(10))  # x0 = center of [-1, 1]
    np.testing.assert_array_equal(es.ask(), es.ask())
    assert es.generation == 0 and es.sigma == 0.5


def test_state_with_a_pending_ask_gives_the_same_candidates():
    es = CMAES(4, 11, population=6)
    es.run_generation(neg_sphere)
    pending = es.ask()  # asked, not yet told: the state holds only the told generations
    other = CMAES(4, 0, population=6)  # another seed: the state must carry it
    other.load_state_dict(es.state_dict())
    np.testing.assert_array_equal(other.ask(), pending)


@pytest.mark.parametrize("fun, n, gens, tol", [(neg_sphere, 6, 150, 1e-10), (neg_rosenbrock, 5, 600, 1e-8)])
def test_solves_closed_form(fun, n, gens, tol):
    es = CMAES(n, 3)
    for _ in range(gens):
        es.run_generation(fun)
    optimum = SHIFT[:n] if fun is neg_sphere else np.ones(n)
    assert -es.best_f < tol
    np.testing.assert_allclose(es.best_x, optimum, atol=1e-4)
    assert es.best_f == pytest.approx(float(fun(es.best_x[None])[0]), abs=0)


def test_nan_fitness_is_worst():
    es = CMAES(3, 1, population=6)
    X = es.ask()
    f = neg_sphere(X)
    f[np.argmax(f)] = np.nan
    es.tell(f)
    assert es.best_f == np.nanmax(f)


def test_checkpoint_roundtrip_mid_run_continues_identically(tmp_path):
    make = lambda: CMAES(5, np.random.default_rng([0, 1]), population=7)  # noqa: E731
    resumed, whole, (gen, evals, best_f, best_x, cut) = resumed_and_whole(make, neg_rosenbrock, 8, 3, tmp_path)
    assert (gen, evals, best_f) == (3, 21, cut.best_f) and np.array_equal(best_x, cut.best_x)  # the replayed hall of fame
    np.testing.assert_array_equal(resumed.ask(), whole.ask())
    assert resumed.best_f == whole.best_f and resumed.sigma == whole.sigma


def test_a_replay_that_does_not_reproduce_is_refused():
    es = CMAES(4, 2)
    for _ in range(3):
        es.run_generation(neg_sphere)
    state = es.state_dict()
    state["fitness"] = state["fitness"].copy()
    row = state["fitness"][1]  # a log that did not produce the stored mean: pycma uses ranks, so change one
    row[0] = row.min() - 1.0 if row[0] == row.max() else row.max() + 1.0
    with pytest.raises(ConfigError, match="checkpoint: replaying 3 generations"):
        CMAES(4, 2).load_state_dict(state)


@pytest.mark.parametrize("kwargs, key", [
    (dict(population=1), "optimizer.population"),
    (dict(population=2.5), "optimizer.population"),
    (dict(sigma0=0.0), "optimizer.sigma0"),
    (dict(sigma0=float("inf")), "optimizer.sigma0"),
    (dict(x0="zeros"), "optimizer.x0"),
    (dict(init_range=[1.0, -1.0]), "optimizer.init_range"),
    (dict(options={"popsize": 5}), "optimizer.options.popsize"),
    (dict(options={"no_such_option": 1}), "optimizer.options.no_such_option"),
    (dict(mutation_prob=0.3), "optimizer.mutation_prob"),
])
def test_bad_settings_rejected(kwargs, key):
    with pytest.raises(ConfigError) as err:
        CMAES(4, 0, **kwargs)
    assert err.value.key == key and "\n" not in str(err.value)


def test_pycma_options_pass_through():
    es = CMAES(4, 0, options={"CMA_diagonal": True})
    assert es.es.opts["CMA_diagonal"] is True


def test_without_cma_a_one_line_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "cma", None)  # import cma now raises ImportError
    with pytest.raises(ConfigError) as err:
        CMAES(4, 0)
    assert str(err.value) == "optimizer.name: 'cmaes' needs the cma package (pycma): pip install cma"
