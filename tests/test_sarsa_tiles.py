"""Hashed tile coding: the numba kernels against the plain-Python transcription of Sutton's code."""

import numpy as np
import pytest

from plasticrl.sarsa import reference
from plasticrl.sarsa.tiles import RNDSEQ, make_rndseq, tiles, tiles_per_action

MEMORY = 10**6


def kernel_tiles(floats, ints, n_tilings, memory=MEMORY):
    fl = np.asarray(floats, dtype=np.float64)
    it = np.asarray(ints, dtype=np.int64) if len(ints) else np.zeros(1, dtype=np.int64)
    out = np.full(n_tilings, -1, dtype=np.int64)
    tiles(fl, fl.shape[0], it, len(ints), n_tilings, memory, RNDSEQ, out)
    return out


def test_hash_table_is_fixed_and_matches_reference():
    assert RNDSEQ.shape == (2048,)
    assert RNDSEQ.min() >= 0 and RNDSEQ.max() < 2**32
    assert list(RNDSEQ) == reference.rndseq()
    assert np.array_equal(make_rndseq(), RNDSEQ)
    assert len(set(RNDSEQ.tolist())) == 2048


@pytest.mark.parametrize("n_tilings", [1, 4, 8, 12, 20])
@pytest.mark.parametrize("n_floats", [1, 2, 3, 5])
def test_kernel_equals_reference(n_tilings, n_floats):
    rng = np.random.default_rng(1000 * n_tilings + n_floats)
    for k in range(40):
        # mostly the agent's range [0, 16], some negative and beyond-range values, some exact grid points
        floats = rng.uniform(-3.0, 19.0, n_floats)
        if k % 5 == 0:
            floats = np.round(floats * n_tilings) / n_tilings
        n_ints = k % 3
        ints = list(rng.integers(-5, 5, n_ints))
        memory = MEMORY if k % 4 else int(rng.integers(1000, 5000))
        got = kernel_tiles(floats, ints, n_tilings, memory)
        want = reference.tiles(list(floats), ints, n_tilings, memory)
        assert got.tolist() == want, (floats, ints, n_tilings, memory)


@pytest.mark.parametrize("n_tilings,n_floats,n_actions", [(12, 2, 3), (20, 3, 3), (10, 4, 2), (12, 4, 3)])
def test_tiles_per_action_equals_tiles_with_action_int(n_tilings, n_floats, n_actions):
    rng = np.random.default_rng(7)
    out = np.zeros((n_actions, n_tilings), dtype=np.int64)
    for _ in range(30):
        fl = rng.uniform(-1.0, 17.0, n_floats)
        tiles_per_action(fl, n_floats, n_actions, n_tilings, MEMORY, RNDSEQ, out)
        for a in range(n_actions):
            assert out[a].tolist() == kernel_tiles(fl, [a], n_tilings).tolist()
            assert out[a].tolist() == reference.tiles(list(fl), [a], n_tilings, MEMORY)


@pytest.mark.parametrize("n_tilings", [8, 12, 20])
def test_a_point_activates_n_tilings_distinct_features(n_tilings):
    rng = np.random.default_rng(3)
    for _ in range(200):
        t = kernel_tiles(rng.uniform(0, 16, 2), [int(rng.integers(3))], n_tilings)
        assert len(set(t.tolist())) == n_tilings
        assert t.min() >= 0 and t.max() < MEMORY


@pytest.mark.parametrize("n_tilings", [4, 8, 12])
def test_one_dimension_overlap_is_one_minus_distance(n_tilings):
    # 1-D: tiling j's boundaries sit at j/nT + integers, so points k/nT apart share nT - k tiles
    # (and none once a full tile width apart)
    # (points at the middle of quantisation cells, clear of rounding at the boundaries)
    for m in (0, 36, 7 * n_tilings + 1, 101):
        a = set(kernel_tiles([(m + 0.5) / n_tilings], [], n_tilings).tolist())
        for k in range(0, 2 * n_tilings):
            b = set(kernel_tiles([(m + k + 0.5) / n_tilings], [], n_tilings).tolist())
            assert len(a & b) == max(n_tilings - k, 0), (m, k)


def test_near_points_share_most_far_points_share_none():
    rng = np.random.default_rng(11)
    n_t = 12
    near, far = [], []
    for _ in range(200):
        x = rng.uniform(0, 16, 2)
        a = set(kernel_tiles(x, [1], n_t).tolist())
        near.append(len(a & set(kernel_tiles(x + rng.uniform(-0.05, 0.05, 2), [1], n_t).tolist())))
        far.append(len(a & set(kernel_tiles(x + np.array([1.5, 0.0]), [1], n_t).tolist())))
    assert np.mean(near) >= 0.85 * n_t
    assert max(far) <= 1  # none but for a hash collision
    # the action (an int) separates feature sets entirely
    x = np.array([5.3, 8.1])
    assert not set(kernel_tiles(x, [0], n_t).tolist()) & set(kernel_tiles(x, [1], n_t).tolist())


def test_deterministic():
    x = np.array([3.14159, 11.5, 0.2])
    first = kernel_tiles(x, [2], 20)
    assert np.array_equal(first, kernel_tiles(x, [2], 20))
    assert first.tolist() == reference.tiles(list(x), [2], 20, MEMORY)
