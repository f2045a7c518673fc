"""CoSyNe (plasticrl.optim.cosyne) and CMA-CoSyNe (plasticrl.optim.memetic). Fitness is maximised."""

import copy

import numpy as np
import pytest

from plasticrl.errors import ConfigError
from plasticrl.optim import (
    CMACoSyNe,
    CoSyNe,
    cauchy_mutation,
    cma_local_search,
    one_point_crossover,
    permute_subpopulations,
)


def neg_sphere(X):
    return -np.sum(X**2, axis=1)


def bumps(X):
    """Separable: one Gaussian bump per coordinate at 0.5; maximum n."""
    return np.sum(np.exp(-((X - 0.5) ** 2) / 0.02), axis=1)


def row_in(row, P):
    return bool(np.any(np.all(P == row, axis=1)))


# ---------------------------------------------------------------------------- operators on their own
def test_permutation_keeps_column_multisets_and_frozen_rows():
    rng = np.random.default_rng(0)
    P = rng.standard_normal((30, 7))
    frozen = np.zeros(30, dtype=bool)
    frozen[[0, 5, 29]] = True
    for prob in (0.3, 1.0):
        Q = permute_subpopulations(P, prob, rng, frozen)
        np.testing.assert_array_equal(np.sort(Q, axis=0), np.sort(P, axis=0))
        np.testing.assert_array_equal(Q[frozen], P[frozen])
    Q = permute_subpopulations(P, 1.0, rng)
    np.testing.assert_array_equal(np.sort(Q, axis=0), np.sort(P, axis=0))
    assert np.mean(Q != P) > 0.9  # prob 1: nearly every entry moves
    np.testing.assert_array_equal(permute_subpopulations(P, 0.0, rng), P)


def test_one_point_crossover_per_segment():
    rng = np.random.default_rng(1)
    k = 200
    p1 = np.zeros((k, 7))
    p2 = np.ones((k, 7))
    c = one_point_crossover(p1, p2, (3, 4), rng)
    for seg in (slice(0, 3), slice(3, 7)):
        s = c[:, seg]
        assert np.all(np.diff(s, axis=1) >= 0)  # head from p1 (0), tail from p2 (1): one cut
        assert np.all(s[:, 0] == 0) and np.all(s[:, -1] == 1)  # cut strictly inside: both contribute
    assert len({tuple(r) for r in c}) > 5
    c1 = one_point_crossover(p1[:, :1], p2[:, :1], (1,), rng)
    np.testing.assert_array_equal(c1, 0.0)  # length-1 segment comes from p1


def test_cauchy_mutation_probability():
    rng = np.random.default_rng(2)
    X = np.zeros((500, 20))
    np.testing.assert_array_equal(cauchy_mutation(X, 0.0, 0.3, rng), X)
    assert np.all(cauchy_mutation(X, 1.0, 0.3, rng) != 0)
    frac = np.mean(cauchy_mutation(X, 0.3, 0.3, rng) != 0)
    assert 0.28 < frac < 0.32
    # scale: median |C| of a standard Cauchy is 1
    assert 0.27 < np.median(np.abs(cauchy_mutation(X, 1.0, 0.3, rng))) < 0.33


# ---------------------------------------------------------------------------- CoSyNe invariants
def test_shapes_and_counters():
    es = CoSyNe(6, np.random.default_rng(0), population=24)
    for g in range(5):
        X = es.ask()
        assert X.shape == (24, 6)
        es.tell(neg_sphere(X))
        assert es.P.shape == (24, 6) and es.generation == g + 1
    assert es.evaluations == 5 * 24
    assert es.params.n_parents == 6 and es.params.offspring == 6


def test_initial_range():
    es = CoSyNe(5, 0, population=100, init_range=(-2.0, 3.0))
    assert es.P.min() >= -2.0 and es.P.max() < 3.0 and es.P.min() < -1.5 and es.P.max() > 2.5


@pytest.mark.parametrize("n_offspring", [None, 7])
def test_offspring_replace_worst_rows(n_offspring):
    m, n = 20, 8
    es = CoSyNe(n, np.random.default_rng(3), population=m, n_offspring=n_offspring, permutation_prob=0.0,
                mutation_prob=0.0)
    k = es.params.offspring
    assert k == (5 if n_offspring is None else 7)
    X = es.ask()
    f = neg_sphere(X)
    es.tell(f)
    ranked = X[np.argsort(-f, kind="stable")]
    np.testing.assert_array_equal(es.P[: m - k], ranked[: m - k])  # survivors, in rank order
    parents = ranked[: es.params.n_parents]
    children = es.P[m - k:]
    for c in children:  # no mutation: every weight comes from a parent at the same position
        assert all(c[j] in parents[:, j] for j in range(n))
        assert not row_in(c, ranked)  # a crossover of two distinct parents is a new row


def test_elite_row_survives_intact():
    es = CoSyNe(10, np.random.default_rng(4), population=20)  # elitism on, permutation prob 1
    for _ in range(20):
        X = es.ask()
        f = neg_sphere(X)
        best = X[np.argmax(f)]
        es.tell(f)
        np.testing.assert_array_equal(es.P[0], best)


def test_without_elitism_best_row_is_destroyed():
    es = CoSyNe(10, np.random.default_rng(4), population=20, elitism=False)
    survived = 0
    for _ in range(20):
        X = es.ask()
        f = neg_sphere(X)
        best = X[np.argmax(f)]
        es.tell(f)
        survived += row_in(best, es.P)
    assert survived == 0


def test_permute_offspring_switch():
    m, n = 20, 10
    es = CoSyNe(n, np.random.default_rng(5), population=m, permute_offspring=False, mutation_prob=1.0)
    X = es.ask()
    f = neg_sphere(X)
    # reproduce the children the generator will draw: same generator state, same order of draws
    probe = copy.deepcopy(es)
    probe.params = type(es.params)(**{**es.params.__dict__, "permutation_prob": 0.0})
    probe.tell(f)
    es.tell(f)
    np.testing.assert_array_equal(es.P[m - es.params.offspring:], probe.P[m - es.params.offspring:])
    np.testing.assert_array_equal(es.P[0], probe.P[0])  # the elite
    assert np.any(es.P[1: m - es.params.offspring] != probe.P[1: m - es.params.offspring])


def test_hall_of_fame_monotone_and_consistent():
    es = CoSyNe(8, np.random.default_rng(6), population=16, elitism=False)
    seen, prev = -np.inf, -np.inf
    for _ in range(40):
        X = es.ask()
        f = bumps(X)
        seen = max(seen, f.max())
        es.tell(f)
        assert es.best_f >= prev
        prev = es.best_f
        assert es.best_f == seen
        assert bumps(es.best_x[None])[0] == es.best_f


@pytest.mark.parametrize(
    "fun, bound",
    [
        (neg_sphere, -5e-3),  # measured best after 300 generations: -1.0e-3
        (bumps, 9.95),  # measured 9.992 of a maximum 10
    ],
)
def test_cosyne_optimises_separable_functions(fun, bound):
    es = CoSyNe(10, np.random.default_rng(0), population=40)
    for _ in range(300):
        es.run_generation(fun)
    assert es.best_f > bound


def test_same_seed_same_run():
    def run(seed):
        es = CoSyNe(6, np.random.default_rng(seed), population=12)
        for _ in range(20):
            es.run_generation(bumps)
        return es.P, es.best_x

    a, b, c = run(7), run(7), run(8)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_state_dict_roundtrip():
    es = CoSyNe(6, np.random.default_rng(9), population=12)
    for _ in range(10):
        es.run_generation(bumps)
    saved = copy.deepcopy(es.state_dict())
    ref = [es.run_generation(bumps) for _ in range(10)]
    fresh = CoSyNe(6, np.random.default_rng(0), population=12)
    fresh.load_state_dict(saved)
    got = [fresh.run_generation(bumps) for _ in range(10)]
    np.testing.assert_array_equal(np.array(ref), np.array(got))
    np.testing.assert_array_equal(es.P, fresh.P)
    assert es.best_f == fresh.best_f and es.generation == fresh.generation == 20


@pytest.mark.parametrize(
    "kwargs, key",
    [
        (dict(population=3), "optimizer.population"),
        (dict(mutation_prob=1.5), "optimizer.mutation_prob"),
        (dict(mutation_prob=-0.1), "optimizer.mutation_prob"),
        (dict(permutation_prob=2.0), "optimizer.permutation_prob"),
        (dict(mutation_scale=0.0), "optimizer.mutation_scale"),
        (dict(mutation_scale=-0.3), "optimizer.mutation_scale"),
        (dict(n_offspring=0), "optimizer.n_offspring"),
        (dict(population=20, n_offspring=16), "optimizer.n_offspring"),
        (dict(init_range=(1.0, -1.0)), "optimizer.init_range"),
        (dict(segments=(3, 3)), "optimizer.segments"),
        (dict(elitism="yes"), "optimizer.elitism"),
    ],
)
def test_bad_settings_rejected(kwargs, key):
    with pytest.raises(ConfigError) as err:
        CoSyNe(5, 0, **kwargs)
    assert err.value.key == key and str(err.value).startswith(key + ": ")
    assert "got" in str(err.value)


def test_population_message():
    with pytest.raises(ConfigError, match=r"^optimizer\.population: must be an integer >= 4, got 3$"):
        CoSyNe(5, 0, population=3)


# ---------------------------------------------------------------------------- CMA-CoSyNe
def test_local_search_improves_and_counts():
    X = np.random.default_rng(0).uniform(-1, 1, (6, 4))
    calls = []

    def evaluate(Y):
        calls.append(len(Y))
        return neg_sphere(Y)

    res = cma_local_search(X, evaluate, rng=np.random.default_rng(1), iterations=20, sigma=0.3)
    assert calls == [6] * 21 and res.evaluations == 6 * 21
    assert np.all(res.f >= neg_sphere(X)) and np.mean(res.f > neg_sphere(X)) > 0.5
    np.testing.assert_array_equal(res.f, neg_sphere(res.x))


def test_memetic_generation_counts_and_first_fitness():
    m, iters = 12, 5
    calls = []

    def evaluate(Y):
        calls.append(len(Y))
        return neg_sphere(Y)

    mem = CMACoSyNe(6, np.random.default_rng(2), population=m, cma_iterations=iters, cma_sigma=0.3)
    plain = CoSyNe(6, np.random.default_rng(2), population=m)
    np.testing.assert_array_equal(mem.P, plain.P)  # same initial rows for the same seed
    f = mem.run_generation(evaluate)
    assert mem.generation == 1 and calls == [m] * (1 + iters) and mem.evaluations == m * (1 + iters)
    assert np.all(f >= neg_sphere(plain.P))  # elitist local search never worsens a row


def test_memetic_beats_plain_cosyne_per_generation():
    # measured best after 10 generations (m = 20, n = 10, sigma 0.3), seeds 0-4:
    # CMA-CoSyNe -0.04 .. -0.05, CoSyNe -0.19 .. -0.61
    for seed in range(5):
        mem = CMACoSyNe(10, np.random.default_rng(seed), population=20, cma_sigma=0.3, mutation_prob=0.3, mutation_scale=0.3)
        plain = CoSyNe(10, np.random.default_rng(seed), population=20)
        for _ in range(10):
            mem.run_generation(neg_sphere)
            plain.run_generation(neg_sphere)
        assert mem.best_f > plain.best_f, seed


@pytest.mark.parametrize("lamarckian", [True, False])
def test_lamarckian_writes_back(lamarckian):
    mem = CMACoSyNe(5, np.random.default_rng(3), population=12, cma_iterations=10, cma_sigma=0.3,
                    lamarckian=lamarckian)
    start = mem.ask()
    f = mem.run_generation(neg_sphere)
    j = int(np.argmax(f))
    assert mem.best_f == f[j] and neg_sphere(mem.best_x[None])[0] == f[j]  # hall of fame: improved weights
    assert not np.array_equal(mem.best_x, start[j])
    # with elitism the best row stays intact as row 0: the improved weights (Lamarckian) or the start row
    np.testing.assert_array_equal(mem.P[0], mem.best_x if lamarckian else start[j])


def test_memetic_state_dict_mid_generation():
    def make(seed):
        return CMACoSyNe(4, np.random.default_rng(seed), population=8, cma_iterations=6, cma_sigma=0.5)

    mem = make(4)
    mem.run_generation(bumps)
    for _ in range(3):  # stop inside the second generation's local search
        mem.tell(bumps(mem.ask()))
    saved = copy.deepcopy(mem.state_dict())
    ref = [mem.run_generation(bumps) for _ in range(3)]
    fresh = make(0)
    fresh.load_state_dict(saved)
    got = [fresh.run_generation(bumps) for _ in range(3)]
    np.testing.assert_array_equal(np.array(ref), np.array(got))
    np.testing.assert_array_equal(mem.P, fresh.P)
    assert mem.evaluations == fresh.evaluations


@pytest.mark.parametrize(
    "kwargs, key",
    [
        (dict(cma_iterations=0), "optimizer.cma_iterations"),
        (dict(cma_sigma=0.0), "optimizer.cma_sigma"),
        (dict(cma_sigma=-1.0), "optimizer.cma_sigma"),
        (dict(population=2), "optimizer.population"),
        (dict(lamarckian=None), "optimizer.lamarckian"),
    ],
)
def test_memetic_bad_settings(kwargs, key):
    with pytest.raises(ConfigError) as err:
        CMACoSyNe(5, 0, **kwargs)
    assert err.value.key == key


# ---------------------------------------------------------------------------- the released scheme (CoSyNE 1.1)


def released(m=8, n=3, **kw):
    kw = {"population": m, "scheme": "cosyne11", "stagnation": None, **kw}
    return CoSyNe(n, np.random.default_rng(7), **kw)


def test_cosyne11_one_generation_followed_by_hand():
    """One generation of CoSyNE.cpp's recombine, mutation and getNetworks, followed with a twin generator:
    the rows ranked, member j of the top quarter mating randint(j) (member 0: randint(m//4)), two complementary
    children per pair appended, every row from m//4 on mutated, the children kept out of the permutation."""
    es = released(mutation_prob=0.5)
    twin = np.random.default_rng(7)
    P0 = twin.uniform(-1, 1, size=(8, 3))
    assert np.array_equal(es.ask(), P0)  # the first generation evaluates the m initial rows
    f = np.array([3.0, -1.0, 7.0, 0.5, 2.0, -4.0, 6.0, 1.0])
    es.tell(f)
    # by hand
    S = P0[np.argsort(-f, kind="stable")]
    assert np.array_equal(S[:2], P0[[2, 6]])
    mates = [int(twin.integers(2)), int(twin.integers(1))]  # j = 0: any of the top quarter; j = 1: one of [0, 1)
    assert mates[1] == 0
    cut = twin.integers(1, 3, size=2)
    kids = []
    for j, (mate, c) in enumerate(zip(mates, cut)):
        a, b = S[j], S[mate]
        kids += [np.r_[a[:c], b[c:]], np.r_[b[:c], a[c:]]]
    Q = np.vstack([S, kids])
    mask = twin.random((10, 3)) < 0.5
    noise = twin.standard_cauchy((10, 3))
    Q[2:] = Q[2:] + np.where(mask, 0.3 * noise, 0.0)  # mutation_scale 0.3
    marks = twin.random((12, 3)) < 1.0
    marks[8:] = False  # never evaluated: out of the permutation
    R = Q.copy()
    for i in range(3):
        idx = np.flatnonzero(marks[:, i])
        R[idx, i] = Q[twin.permutation(idx), i]
    assert np.array_equal(es.ask(), R)
    assert es.P.shape == (12, 3) and es.evaluations == 8 and es.generation == 1
    assert np.array_equal(es.P[8:], Q[8:])  # the children in place
    assert list(es.fresh) == [False] * 8 + [True] * 4
    # the next generation evaluates 1.5 m rows, then drops the worst m/2 before breeding
    es.tell(np.arange(12.0))
    assert es.P.shape == (12, 3) and es.evaluations == 20


def test_cosyne11_structure_without_mutation_or_permutation():
    """With mutation and permutation off the generation is visible as it is: the top m rows by fitness
    survive in rank order, the worst m/2 of 1.5 m are gone, children are complementary one-point pairs of
    member j and a mate below it (member 0: any of the top quarter)."""
    es = released(m=8, mutation_prob=0.0, permutation_prob=0.0)
    P0 = es.ask()
    es.tell(np.arange(8.0))  # row 7 best
    G1 = es.ask()
    assert np.array_equal(G1[:8], P0[::-1])  # ranked, best first
    f = np.array([5.0, 4, 3, 2, 1, 0, -1, -2, 9, 8, -9, -8])  # two children beat every survivor
    es.tell(f)
    S = es.ask()
    keep = np.argsort(-f, kind="stable")[:8]
    assert np.array_equal(S[:8], G1[keep])  # the worst m/2 (rows 10, 11, 6, 7 of G1) are gone
    for (a, b), mates in (((8, 9), (0, 1)), ((10, 11), (0,))):
        j = a // 2 - 4
        ok = []
        for mate in mates:
            pa, pb = S[j], S[mate]
            c1, c2 = S[a], S[b]
            ok.append(c1[0] == pa[0] and c1[2] == pb[2] and c2[0] == pb[0] and c2[2] == pa[2]
                      and all(sorted([c1[i], c2[i]]) == sorted([pa[i], pb[i]]) for i in range(3)))
        assert any(ok), (a, b)


def test_cosyne11_mutates_every_row_below_the_top_quarter_and_permutes_the_evaluated_best_too():
    es = released(m=8, mutation_prob=1.0, permutation_prob=0.0)
    es.tell(np.arange(8.0))
    S = es.ask()
    es2 = released(m=8, mutation_prob=1.0, permutation_prob=0.0)
    P0 = es2.ask()
    top = P0[[7, 6]]
    assert np.array_equal(S[:2], top)  # the top quarter is not mutated
    assert not any(row_in(r, P0) for r in S[2:8])  # every survivor below it is
    # with permutation on, the best row is permuted (no elitism in the release)
    es3 = released(m=8, mutation_prob=0.0, permutation_prob=1.0)
    es3.tell(np.arange(8.0))
    assert not row_in(P0[7], es3.ask()[:8])


def test_cosyne11_stagnation_burst_mutates_around_the_best_and_skips_recombination():
    es = released(m=8, stagnation=3)
    es.tell(np.arange(8.0))
    best = es.best_x.copy()
    es.tell(np.full(12, 1.0))  # no better: phase best pushed again
    assert es.bursts == 0
    es.tell(np.full(12, 1.0))  # 3 generations with no gain over the one 2 generations ago: burst
    assert es.bursts == 1 and es.P.shape == (12, 3) and es.fresh.all() and es.phase_best == -np.inf
    dev = np.abs(es.P - best)
    assert np.median(dev) < 0.2  # Cauchy(0.05) around the best network
    es.tell(np.arange(12.0))  # the next generation evaluates the burst rows, then recombines
    assert es.P.shape == (12, 3) and es.fresh.sum() == 4


def test_cosyne11_resume_mid_run_equals_uninterrupted(tmp_path):
    from .conftest import resumed_and_whole

    make = lambda: released(m=12, n=4, stagnation=3)  # noqa: E731
    resumed, whole, _ = resumed_and_whole(make, neg_sphere, 9, 4, tmp_path)
    assert np.array_equal(resumed.P, whole.P) and resumed.best_f == whole.best_f and resumed.bursts == whole.bursts
    assert np.array_equal(resumed.fresh, whole.fresh) and resumed.perf == whole.perf


def test_cosyne11_optimises_and_under_cma_cosyne():
    es = released(m=40, n=5, mutation_prob=0.3)
    for _ in range(60):
        es.run_generation(neg_sphere)
    assert es.best_f > -0.05
    memetic = CMACoSyNe(4, 3, population=8, cma_iterations=2, scheme="cosyne11")
    sizes = []
    for _ in range(3):
        sizes.append(memetic.ask().shape[0])
        memetic.run_generation(neg_sphere)
    assert sizes == [8, 12, 12]


@pytest.mark.parametrize("kwargs, key", [
    (dict(scheme="gomez"), "optimizer.scheme"),
    (dict(scheme="cosyne11", stagnation=1), "optimizer.stagnation"),
    (dict(scheme="cosyne11", stagnation=2.5), "optimizer.stagnation"),
    (dict(scheme="cosyne11", n_offspring=2), "optimizer.n_offspring"),
])
def test_cosyne11_bad_settings_rejected(kwargs, key):
    with pytest.raises(ConfigError) as err:
        CoSyNe(5, 0, **kwargs)
    assert err.value.key == key and str(err.value).startswith(key + ": ")
