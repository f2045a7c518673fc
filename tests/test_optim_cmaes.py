"""Batch (1+1)-CMA-ES (plasticrl.optim.cmaes): convergence on closed-form functions, against pycma, batch
independence, checkpoints, validation. The optimiser maximises; these tests minimise ``g`` through
:func:`minimise` (fitness ``-g``).

Figures measured when the tests were written (10 instances, seeds ``spawn_generators(1, 10)``, evaluations
to ``g <= 1e-8`` including the evaluation of x0, median [min-max]):

* sphere n=10, x0 = 1, sigma0 = 1:       2009: 800 [705-947]     2006: 823 [732-912]
* ellipsoid n=5, cond 1e6, x0 = 1:       2009: 1381 [1129-1542]  2006: 2341 [1726-2972]
  isotropic (c_cov = 0, same success rule): not reached in 100,000 evaluations (median g still 1.3)
* ellipsoid n=10, cond 1e6:              2009: 4241 [3918-4516]  2006: 10464 [9174-12423]
* Rosenbrock n=5, x0 = 0:                2009: 1318 [1175-1573]  2006: 2075 [1749-2668]
* Rosenbrock n=10, x0 = 0:               2009: 4560 [4131-4988]  2006: 9209 [7905-10196]
* pycma 4.x (CMAEvolutionStrategy, default popsize, seeds 1-10), same x0/sigma0:
  sphere10 1360, ellipsoid5 1444, ellipsoid10 4075, Rosenbrock5 1656, Rosenbrock10 5115 (medians).

Igel, Suttorp & Hansen (2006) report roughly 1,200-1,500 evaluations on the 10-D sphere (to a smaller target);
our 800 from f(x0) = 10 to 1e-8 is in line with the (1+1)-ES's known ~0.04 n^-1 log-progress per evaluation.
"""

import copy

import numpy as np
import pytest

from plasticrl.errors import ConfigError
from plasticrl.optim import OnePlusOneCMA, minimise, rank_one_update, spawn_generators

TARGET = 1e-8
B = 10


def sphere(X):
    return np.sum(X**2, axis=1)


def ellipsoid(X):
    n = X.shape[1]
    return np.sum(10.0 ** (6.0 * np.arange(n) / (n - 1)) * X**2, axis=1)


def rosenbrock(X):
    return np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2, axis=1)


def evals_to_target(fun, x0_row, n_inst, iterations, variant, seed=1, **kw):
    x0 = np.tile(np.asarray(x0_row, dtype=float), (n_inst, 1))
    res = minimise(fun, x0, 1.0, iterations, spawn_generators(seed, n_inst), target=TARGET, variant=variant, **kw)
    return res.evals_to_target


def test_rank_one_update_factors():
    rng = np.random.default_rng(0)
    n = 6
    A = rng.standard_normal((3, n, n)) + 3 * np.eye(n)
    A_inv = np.linalg.inv(A)
    v = rng.standard_normal((3, n))
    v[2] = 0.0  # w = 0: C' = alpha C, no 0/0
    w = np.einsum("kij,kj->ki", A_inv, v)
    alpha = np.array([0.9, 0.8, 0.7])
    A2, A2_inv = rank_one_update(A, A_inv, v, w, alpha, 0.1)
    for k in range(3):
        C_new = alpha[k] * A[k] @ A[k].T + 0.1 * np.outer(v[k], v[k])
        np.testing.assert_allclose(A2[k] @ A2[k].T, C_new, atol=1e-12)
        np.testing.assert_allclose(A2_inv[k] @ A2[k], np.eye(n), atol=1e-12)


@pytest.mark.parametrize("variant", ["2009", "2006"])
def test_factors_follow_explicit_covariance_recursion(variant):
    """A A^T equals C from the explicit-covariance (1+1)-CMA-ES recursion (Igel, Hansen & Roth 2007 form),
    including the p_succ >= p_thresh branch (forced here by a fitness that is often tied)."""
    n = 4
    es = OnePlusOneCMA(np.zeros((1, n)), 0.0, 0.5, 5, variant=variant)
    P = es.params
    C, p_c, p_succ = np.eye(n), np.zeros(n), P.p_target
    fit_rng = np.random.default_rng(0)
    branches = set()
    for _ in range(300):
        x, sigma = es.x[0].copy(), es.sigma[0]
        y = (es.ask()[0] - x) / sigma
        f_new = fit_rng.choice([es.f[0], es.f[0] - 1.0, es.f[0] + 1.0], p=[0.5, 0.3, 0.2])
        ok = f_new >= es.f[0]
        es.tell(np.array([f_new]))
        p_succ = (1 - P.c_p) * p_succ + P.c_p * ok
        if ok:
            low = p_succ < P.p_thresh
            branches.add(bool(low))
            if variant == "2006":
                if low:
                    C = (1 - P.c_cov) * C + P.c_cov * np.outer(y, y)
            elif low:
                p_c = (1 - P.c_c) * p_c + np.sqrt(P.c_c * (2 - P.c_c)) * y
                C = (1 - P.c_cov) * C + P.c_cov * np.outer(p_c, p_c)
            else:
                p_c = (1 - P.c_c) * p_c
                C = (1 - P.c_cov) * C + P.c_cov * (np.outer(p_c, p_c) + P.c_c * (2 - P.c_c) * C)
        np.testing.assert_allclose(es.A[0] @ es.A[0].T, C, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(es.A_inv[0] @ es.A[0], np.eye(n), atol=1e-9)
    assert branches == {True, False}


@pytest.mark.parametrize("variant", ["2009", "2006"])
def test_sphere10(variant):
    e = evals_to_target(sphere, np.ones(10), B, 3000, variant)
    assert np.all(e > 0)
    # measured median ~800, max ~950 (both variants)
    assert np.median(e) <= 1100 and e.max() <= 1400


@pytest.mark.parametrize("variant", ["2009", "2006"])
def test_rosenbrock5(variant):
    e = evals_to_target(rosenbrock, np.zeros(5), B, 6000, variant)
    assert np.all(e > 0), e  # measured max 1573 (2009), 2668 (2006)
    assert np.median(e) <= {"2009": 2000, "2006": 3000}[variant]


def test_ellipsoid_covariance_adapts():
    """Condition 1e6, n = 5: the CMA-ES needs ~1.4k (2009) / ~2.3k (2006) evaluations; the isotropic (1+1)-ES
    with the same success rule (c_cov = 0) does not get there in 20x the larger of the two."""
    med = {}
    for variant in ("2009", "2006"):
        e = evals_to_target(ellipsoid, np.ones(5), B, 8000, variant)
        assert np.all(e > 0), (variant, e)
        med[variant] = np.median(e)
    assert med["2009"] <= 2000 and med["2006"] <= 3500
    assert med["2009"] < med["2006"]  # the evolution path helps (Suttorp et al. 2009)
    budget = int(20 * max(med.values()))
    iso = minimise(ellipsoid, np.ones((4, 5)), 1.0, budget, spawn_generators(2, 4), target=TARGET, c_cov=0.0)
    assert np.all(iso.evals_to_target < 0)  # i.e. ratio isotropic / CMA > 20
    assert np.median(iso.f) > 1e3 * TARGET


def test_isotropic_keeps_identity():
    es = OnePlusOneCMA(np.ones((2, 3)), -3.0, 0.5, 0, c_cov=0.0)
    for _ in range(50):
        es.tell(-sphere(es.ask()))
    np.testing.assert_array_equal(es.A, np.broadcast_to(np.eye(3), (2, 3, 3)))


def _pycma_evals(fun, x0, seeds):
    cma = pytest.importorskip("cma")
    out = []
    for s in seeds:
        es = cma.CMAEvolutionStrategy(x0, 1.0, {"ftarget": TARGET, "seed": s, "verbose": -9, "maxfevals": 50_000})
        es.optimize(lambda x: float(fun(np.asarray(x)[None])[0]))
        assert es.result.fbest <= TARGET
        out.append(es.result.evaluations)
    return float(np.median(out))


@pytest.mark.parametrize(
    "name, fun, x0, variant, factor",
    [
        # measured ratios ours/pycma: sphere 0.59 (2009) 0.61 (2006); ellipsoid10 1.04; Rosenbrock10 0.89
        ("sphere10", sphere, np.ones(10), "2009", 0.8),
        ("sphere10", sphere, np.ones(10), "2006", 0.8),
        ("ellipsoid10", ellipsoid, np.ones(10), "2009", 1.5),
        ("rosenbrock10", rosenbrock, np.zeros(10), "2009", 1.3),
    ],
)
def test_against_pycma(name, fun, x0, variant, factor):
    ours = evals_to_target(fun, x0, 5, 20_000, variant)
    assert np.all(ours > 0)
    theirs = _pycma_evals(fun, x0, seeds=range(1, 6))
    assert np.median(ours) <= factor * theirs, (np.median(ours), theirs)


@pytest.mark.parametrize("variant", ["2009", "2006"])
def test_batch_instances_are_independent(variant):
    """Instance k of a batch run is bit-identical to a B = 1 run fed the same generator seed."""
    k_inst, n = 4, 5
    x0 = np.random.default_rng(3).uniform(-1, 1, (k_inst, n))
    batch = OnePlusOneCMA(x0, -ellipsoid(x0), 0.7, spawn_generators(7, k_inst), variant=variant)
    singles = [
        OnePlusOneCMA(x0[k:k + 1], -ellipsoid(x0[k:k + 1]), 0.7, [spawn_generators(7, k_inst)[k]], variant=variant)
        for k in range(k_inst)
    ]
    for _ in range(400):
        batch.tell(-ellipsoid(batch.ask()))
        for s in singles:
            s.tell(-ellipsoid(s.ask()))
    for k, s in enumerate(singles):
        np.testing.assert_array_equal(batch.x[k], s.x[0])
        np.testing.assert_array_equal(batch.sigma[k], s.sigma[0])
        np.testing.assert_array_equal(batch.A[k], s.A[0])
        np.testing.assert_array_equal(batch.A_inv[k], s.A_inv[0])
    assert not np.allclose(batch.x[0], batch.x[1])


@pytest.mark.parametrize("variant", ["2009", "2006"])
@pytest.mark.parametrize("pending", [False, True])
def test_state_dict_roundtrip(variant, pending):
    x0 = np.zeros((3, 5))
    es = OnePlusOneCMA(x0, -rosenbrock(x0), 1.0, np.random.default_rng(11), variant=variant)
    for _ in range(150):
        es.tell(-rosenbrock(es.ask()))
    if pending:
        es.ask()
    saved = copy.deepcopy(es.state_dict())

    def continue_run(opt):
        xs = []
        for _ in range(150):
            opt.tell(-rosenbrock(opt.ask()))
            xs.append(opt.x.copy())
        return np.array(xs), opt.sigma.copy(), opt.A.copy()

    ref = continue_run(es)
    fresh = OnePlusOneCMA(x0, 0.0, 1.0, np.random.default_rng(999), variant=variant)
    fresh.load_state_dict(saved)
    got = continue_run(fresh)
    for a, b in zip(ref, got):
        np.testing.assert_array_equal(a, b)


def test_maximisation_and_ties():
    es = OnePlusOneCMA(np.zeros((4, 2)), np.array([1.0, 1.0, 1.0, 1.0]), 1.0, 0)
    cand = es.ask()
    success = es.tell(np.array([2.0, 1.0, 0.5, np.nan]))  # better, tie, worse, NaN
    np.testing.assert_array_equal(success, [True, True, False, False])
    np.testing.assert_array_equal(es.x[:2], cand[:2])
    np.testing.assert_array_equal(es.x[2:], 0.0)
    np.testing.assert_array_equal(es.f, [2.0, 1.0, 1.0, 1.0])
    assert es.sigma[0] > 1.0 and es.sigma[2] < 1.0


@pytest.mark.parametrize(
    "kwargs, key",
    [
        (dict(sigma0=0.0), "optimizer.sigma0"),
        (dict(sigma0=-1.0), "optimizer.sigma0"),
        (dict(p_target=1.5), "optimizer.p_target"),
        (dict(c_p=0.0), "optimizer.c_p"),
        (dict(c_cov=1.0), "optimizer.c_cov"),
        (dict(d=-2.0), "optimizer.d"),
        (dict(variant="2010"), "optimizer.variant"),
        (dict(bogus=1.0), "optimizer.bogus"),
    ],
)
def test_validation(kwargs, key):
    args = dict(x0=np.zeros((2, 3)), f0=0.0, sigma0=1.0, rng=0) | kwargs
    with pytest.raises(ConfigError) as err:
        OnePlusOneCMA(**args)
    assert err.value.key == key and str(err.value).startswith(key + ":")


def test_minimise_rejects_zero_iterations():
    with pytest.raises(ConfigError, match=r"^optimizer\.iterations: must be an integer >= 1, got 0"):
        minimise(sphere, np.ones(3), 1.0, 0, 0)
