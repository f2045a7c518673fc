"""Hashed grid tile coding after Richard Sutton's tile-coding software (``GetTiles``/``tiles``, 2000).

The float variables are expected already scaled so that one unit is one tile width (here: one of the
``nD`` intervals of a variable's range; see :func:`scale_unit`). For ``n_tilings`` tilings:

* quantise: ``q_i = floor(x_i * n_tilings)`` (tile width is ``n_tilings`` in quantised units);
* tiling ``j``: ``coord_i = q_i - mod(q_i - base_i, n_tilings)`` with ``base_i = j * (1 + 2 i)`` —
  each tiling is displaced by ``1 + 2 i`` quantised units in dimension ``i`` (Sutton's asymmetric
  displacement);
* the coordinate vector is ``[coord_0 .. coord_{F-1}, j, ints_0 .. ints_{K-1}]``;
* hashed by Sutton's ``hash_UNH``: ``sum_k RNDSEQ[(c_k + 449 k) mod 2048]  mod memory``.

``RNDSEQ`` (2048 unsigned 32-bit numbers; Sutton fills it from C's ``rand()``) comes here from a fixed
SplitMix64 seed, so tile indices are identical on every machine and run. Sutton's code works in
32-bit ``float``; this one in float64 (only matters for points within ~1e-7 of a tile boundary).
"""

import numpy as np
from numba import njit

from plasticrl.kernels.rng import next_u64

RNDSEQ_SIZE = 2048
HASH_INCREMENT = 449
RNDSEQ_SEED = 0x5EED_711E5  # fixed: the hash table is part of the feature definition


def make_rndseq(seed: int = RNDSEQ_SEED) -> np.ndarray:
    """Sutton's table of 2048 random unsigned 32-bit numbers, from a SplitMix64 stream (low 32 bits)."""
    state = np.array([seed % 2**64], dtype=np.uint64)
    out = np.empty(RNDSEQ_SIZE, dtype=np.int64)
    for k in range(RNDSEQ_SIZE):
        out[k] = int(next_u64(state)) & 0xFFFFFFFF
    return out


RNDSEQ = make_rndseq()


def scale_unit(value, lo, hi, intervals):
    """Scale ``value`` on ``[lo, hi]`` so that ``intervals`` tile widths span the range."""
    return (value - lo) / (hi - lo) * intervals


@njit(cache=True, inline="always")
def _mod(n, k):
    """``n mod k`` in ``[0, k)`` for negative ``n`` too (Sutton's ``mod``)."""
    r = n % k
    return r + k if r < 0 else r


@njit(cache=True)
def _tiling_sum(floats, n_floats, n_tilings, j, rndseq):
    """Hash sum of tiling ``j``'s float coordinates and the tiling index (Sutton's ``GetTiles``):
    each coordinate ``q_i = floor(x_i * nT)`` is moved down to the tiling's grid, offset by ``j (1 + 2i)``."""
    s = np.int64(0)
    for i in range(n_floats):
        q = np.int64(np.floor(floats[i] * n_tilings))
        c = q - _mod(q - j * (1 + 2 * i), n_tilings)
        s += rndseq[_mod(c + HASH_INCREMENT * i, RNDSEQ_SIZE)]
    return s + rndseq[_mod(j + HASH_INCREMENT * n_floats, RNDSEQ_SIZE)]


@njit(cache=True)
def tiles(floats, n_floats, ints, n_ints, n_tilings, memory, rndseq, out):
    """Sutton's ``GetTiles``: write the ``n_tilings`` tile indices of ``(floats[:n_floats], ints[:n_ints])``
    into ``out[:n_tilings]`` (each in ``[0, memory)``)."""
    for j in range(n_tilings):
        s = _tiling_sum(floats, n_floats, n_tilings, j, rndseq)
        for k in range(n_ints):
            s += rndseq[_mod(ints[k] + HASH_INCREMENT * (n_floats + 1 + k), RNDSEQ_SIZE)]
        out[j] = _mod(s, memory)


@njit(cache=True)
def tiles_per_action(floats, n_floats, n_actions, n_tilings, memory, rndseq, out):
    """Tiles of ``floats[:n_floats]`` with each action ``a`` as the one integer: ``out[a, j]`` equals
    ``tiles(floats, n_floats, [a], 1, ...)[j]``. The float part of each tiling's hash sum is computed once
    and the action's term added per action (the sum is the same, so are the indices)."""
    pos_a = HASH_INCREMENT * (n_floats + 1)
    for j in range(n_tilings):
        s = _tiling_sum(floats, n_floats, n_tilings, j, rndseq)
        for a in range(n_actions):
            out[a, j] = _mod(s + rndseq[_mod(a + pos_a, RNDSEQ_SIZE)], memory)


# --------------------------------------------------------------------------- collision-free index


@njit(cache=True)
def _probe(keys, used, key, n_key, start, memory):
    """The slot of the tile ``key[:n_key]``: the first slot from ``start`` on (cyclically) that holds this
    key, or the first empty one, which then takes it (open addressing with linear probing, so two
    different tiles never share a slot). -1 when the table is full."""
    slot = start
    for _ in range(memory):
        if not used[slot]:
            used[slot] = True
            for i in range(n_key):
                keys[slot, i] = key[i]
            return slot
        same = True
        for i in range(n_key):
            if keys[slot, i] != key[i]:
                same = False
                break
        if same:
            return slot
        slot += 1
        if slot == memory:
            slot = 0
    return -1


@njit(cache=True)
def tiles_per_action_exact(floats, n_floats, n_actions, n_tilings, memory, rndseq, keys, used, key, out):
    """Like :func:`tiles_per_action`, with a collision-free index (``sarsa index: exact``): each tile's
    coordinate vector ``[coord_0 .. coord_{F-1}, j, a]`` (what Sutton's code hashes) is stored in the
    table at the slot it first takes, probing from its hashed slot, so ``out[a, j]`` names exactly one
    tile. Returns False if the table (``memory`` slots) is full."""
    pos_a = HASH_INCREMENT * (n_floats + 1)
    n_key = n_floats + 2
    ok = True
    for j in range(n_tilings):
        s = _tiling_sum(floats, n_floats, n_tilings, j, rndseq)
        for i in range(n_floats):
            q = np.int64(np.floor(floats[i] * n_tilings))
            key[i] = q - _mod(q - j * (1 + 2 * i), n_tilings)
        key[n_floats] = j
        for a in range(n_actions):
            key[n_floats + 1] = a
            slot = _probe(keys, used, key, n_key, _mod(s + rndseq[_mod(a + pos_a, RNDSEQ_SIZE)], memory), memory)
            out[a, j] = slot
            ok = ok and slot >= 0
    return ok
