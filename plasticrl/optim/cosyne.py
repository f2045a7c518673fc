"""CoSyNe: Cooperative Synapse NeuroEvolution.

**Fitness is maximised** (rows are ranked by descending fitness; NaN counts as ``-inf``).

Reference: F. Gomez, J. Schmidhuber, R. Miikkulainen (2008). *Accelerated neural evolution through
cooperatively coevolved synapses.* JMLR 9, 937-965, Algorithm 2. The paper reproduced here (Section 3.5) uses
it with permutation probability 1.0, population 200 (mountain car, acrobot) or 100 (NS mountain car),
mutation probability and Cauchy scale 0.3 (0.4 with population 80 for pole balancing, as CMA-CoSyNe).

The population is a matrix ``P[m, n]``: column ``i`` is the subpopulation of weight ``i`` (m reals), row ``j``
is network ``j``. One generation (:meth:`CoSyNe.tell`, after every row's fitness is known):

1. rank the rows by fitness, best first (the JMLR "sort each subpopulation by the fitness of the network its
   weight took part in" is the same thing, since every weight belongs to exactly one network);
2. the top ``ceil(m/4)`` rows (at least 2) are the parents; each of ``n_offspring`` children (default ``m // 4``)
   comes from two distinct parents drawn uniformly at random, by one-point crossover *per neuron segment*
   (``segments``: weight counts per neuron; default one segment, the whole vector, since the learning rule is
   one neuron), then Cauchy mutation: each weight, with probability ``mutation_prob``, gets
   ``+ mutation_scale * C``, ``C`` standard Cauchy;
3. the children replace the worst ``n_offspring`` rows;
4. in each column independently, every member is marked with probability ``permutation_prob`` and the marked
   values are shuffled among themselves (:func:`permute_subpopulations`).

Switches and defaults (choices where the JMLR text is silent or ambiguous):

* ``permute_offspring=True``: the JMLR text says both "permutes all weights except the newly inserted
  offspring" (p. 944) and "permuted all members" (p. 956); the default follows the latter (with
  ``permutation_prob = 1.0`` every member is permuted); ``False`` keeps the new offspring rows intact.
* ``elitism=True``: the best row of the generation is kept out of the permutation, so the best network
  survives intact into the next generation. With permutation probability 1.0 and no elitism the best network
  never survives a generation; the prototype of this project lost its best rules that way (acrobot
  populations collapsed to a -245 plateau after rules of -81 had appeared; see ``shared/semantics.md``).
* JMLR Algorithm 2 also has a variant with a fitness-dependent marking probability; only the constant
  probability (the one the reproduced paper uses) is implemented.
* ``init_range=(-1, 1)``: weights start uniform in this range (JMLR used [-10, 10]; the prototype found
  [-1, 1] to work and [-10, 10] not).
* crossover cut point: uniform in ``1 .. L-1`` inside a segment of length ``L >= 2`` (both parents contribute);
  a segment of length 1 is copied from the first parent. One child per drawn pair.
* ``n_offspring`` must lie in ``1 .. m - n_parents`` so that the parents (and the elite) survive.

``scheme="cosyne11"`` follows Gomez's released CoSyNE 1.1 (``CoSyNE.cpp``: ``recombine``, ``getNetworks`` /
``assignProb``, ``evalPop``, ``handleStagnation``) instead of the JMLR text, step by step:

1. the first generation evaluates the ``m`` initial rows; every later one ``1.5 m`` (the ``m`` survivors and
   their ``m/2`` children); after ranking, rows past ``m`` (the worst ``m/2``) are dropped;
2. the top quarter breeds: member ``j`` of ``0 .. m//4 - 1`` mates member ``randint(j)`` (member 0 a random one
   of the top quarter, itself included), and each pair gives two complementary one-point children (the same cut;
   head of ``j`` and tail of its mate, and the other way round), appended in that order;
3. every row from ``m//4`` on, survivors and children alike, is mutated (each weight with probability
   ``mutation_prob``, ``+ mutation_scale * C``; the release hard-codes the scale 0.3);
4. rows never yet evaluated (the children; every row after a burst) stay out of the permutation; all others
   are in it, the best included (``elitism`` and ``permute_offspring`` are JMLR switches, not read here);
5. stagnation (``stagnation`` generations, null for off): the best fitness since the last burst ("phase
   best") is pushed each generation; when it is no better than ``stagnation - 1`` generations ago, every row
   becomes the hall of fame's weights plus Cauchy noise of scale 0.05, this generation's recombination is
   skipped, and the phase best starts again (at ``-inf``: the release resets it to 0, a fitness our negative
   returns never beat).

Where we differ from the release, and why, is in ``docs/semantics.md`` ("CoSyNe as released").

A hall of fame keeps the best weights ever evaluated (``best_x``, ``best_f``, ``best_generation``); it is
monotone non-decreasing in ``best_f``.

Hyper-parameters: :class:`CoSyNeParams` (frozen). State (``P``, counters, hall of fame, generator state):
:meth:`CoSyNe.state_dict`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from plasticrl.errors import require

from plasticrl.optim.settings import CoSyNeSettings, defaults

SCHEMES = ("jmlr", "cosyne11")

__all__ = ["SCHEMES", "CoSyNeParams", "CoSyNe", "one_point_crossover", "cauchy_mutation", "permute_subpopulations"]


@dataclass(frozen=True)
class CoSyNeParams:
    """CoSyNe hyper-parameters, validated (defaults: :class:`plasticrl.optim.settings.CoSyNeSettings`)."""

    n_weights: int
    population: int
    n_offspring: int | None
    mutation_prob: float
    mutation_scale: float
    permutation_prob: float
    permute_offspring: bool
    elitism: bool
    init_range: tuple[float, float]
    scheme: str = "jmlr"
    stagnation: int | None = 20
    segments: tuple[int, ...] | None = None

    @property
    def n_parents(self) -> int:
        """Top quarter of the population, at least the two a crossover needs."""
        return max(2, math.ceil(self.population / 4))

    @property
    def offspring(self) -> int:
        """Number of children per generation (``n_offspring``, default ``population // 4``)."""
        return self.population // 4 if self.n_offspring is None else int(self.n_offspring)

    @property
    def segment_lengths(self) -> tuple[int, ...]:
        """Weight counts of the neuron segments (default: one segment, the whole vector)."""
        return (self.n_weights,) if self.segments is None else tuple(int(s) for s in self.segments)

    def validate(self, prefix: str = "optimizer") -> None:
        """Raise :class:`ConfigError` naming the offending key for any inadmissible setting."""

        def is_int(v) -> bool:
            return isinstance(v, (int, np.integer)) and not isinstance(v, bool)

        def prob(name: str) -> None:
            v = getattr(self, name)
            require(
                isinstance(v, (int, float, np.number)) and 0.0 <= float(v) <= 1.0,
                f"{prefix}.{name}",
                f"must be a probability in [0, 1], got {v!r}",
            )

        m = self.population
        require(is_int(self.n_weights) and self.n_weights >= 1, f"{prefix}.n_weights",
                f"must be an integer >= 1, got {self.n_weights!r}")
        require(is_int(m) and m >= 4, f"{prefix}.population", f"must be an integer >= 4, got {m!r}")
        prob("mutation_prob")
        prob("permutation_prob")
        s = self.mutation_scale
        require(isinstance(s, (int, float, np.number)) and math.isfinite(s) and s > 0, f"{prefix}.mutation_scale",
                f"Cauchy scale must be a finite number > 0, got {s!r}")
        hi_off = m - self.n_parents
        k = self.n_offspring
        require(k is None or (is_int(k) and 1 <= k <= hi_off), f"{prefix}.n_offspring",
                f"must be an integer in [1, {hi_off}] (population - parents) or null, got {k!r}")
        for name in ("permute_offspring", "elitism"):
            v = getattr(self, name)
            require(isinstance(v, (bool, np.bool_)), f"{prefix}.{name}", f"must be true or false, got {v!r}")
        r = self.init_range
        ok = (isinstance(r, Sequence) and len(r) == 2 and all(isinstance(v, (int, float, np.number)) for v in r)
              and math.isfinite(r[0]) and math.isfinite(r[1]) and r[0] < r[1])
        require(ok, f"{prefix}.init_range", f"must be [low, high] with finite low < high, got {r!r}")
        require(self.scheme in SCHEMES, f"{prefix}.scheme", f"must be one of {list(SCHEMES)}, got {self.scheme!r}")
        st = self.stagnation
        require(st is None or (is_int(st) and st >= 2), f"{prefix}.stagnation",
                f"must be an integer >= 2 (generations without improvement before a burst mutation) or null (off), got {st!r}")
        if self.scheme == "cosyne11":
            require(k is None, f"{prefix}.n_offspring",
                    f"must be null under scheme=cosyne11 (the release makes m/2 children from the top quarter), got {k!r}")
        seg = self.segments
        ok = seg is None or (
            isinstance(seg, Sequence) and len(seg) >= 1 and all(is_int(v) and v >= 1 for v in seg)
            and sum(seg) == self.n_weights
        )
        require(ok, f"{prefix}.segments",
                f"must be positive integers summing to n_weights={self.n_weights}, got {seg!r}")


def one_point_crossover(
    p1: np.ndarray, p2: np.ndarray, segments: Sequence[int], rng: np.random.Generator
) -> np.ndarray:
    """Children (k, n) of parent rows ``p1[k], p2[k]``: one cut per segment, head from ``p1``, tail from ``p2``.

    The cut inside a segment of length ``L >= 2`` is uniform in ``1 .. L-1``; a length-1 segment comes from
    ``p1``. Draws one ``integers`` call per segment of length >= 2 (the first child of :func:`one_point_pairs`).
    """
    return one_point_pairs(p1, p2, segments, rng)[0]


def one_point_pairs(
    p1: np.ndarray, p2: np.ndarray, segments: Sequence[int], rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The two complementary children of each pair ``p1[k], p2[k]`` (the release's ``crossoverOnePoint``): one cut
    per segment, uniform in ``1 .. L-1``; the first child is ``p1``'s head and ``p2``'s tail, the second the other
    way round (a length-1 segment: the first child from ``p1``, the second from ``p2``)."""
    c1, c2 = p1.copy(), p2.copy()
    start = 0
    for L in segments:
        if L >= 2:
            cut = rng.integers(1, L, size=p1.shape[0])
            tail = np.arange(L)[None, :] >= cut[:, None]
            seg = slice(start, start + L)
            c1[:, seg] = np.where(tail, p2[:, seg], p1[:, seg])
            c2[:, seg] = np.where(tail, p1[:, seg], p2[:, seg])
        start += L
    return c1, c2


def cauchy_mutation(X: np.ndarray, prob: float, scale: float, rng: np.random.Generator) -> np.ndarray:
    """``X`` with each entry, independently with probability ``prob``, plus ``scale`` * standard Cauchy."""
    mask = rng.random(X.shape) < prob
    noise = rng.standard_cauchy(X.shape)
    return X + np.where(mask, scale * noise, 0.0)


def permute_subpopulations(
    P: np.ndarray, prob: float, rng: np.random.Generator, frozen: np.ndarray | None = None
) -> np.ndarray:
    """Permute each column of ``P`` (m, n) among its marked members; returns a new array.

    Each member not in ``frozen`` (a boolean mask over rows) is marked with probability ``prob``,
    independently per column; the marked values of a column are shuffled among their own positions. Every
    column keeps its multiset of values; frozen rows keep their values.
    """
    m, n = P.shape
    out = P.copy()
    free = np.ones(m, dtype=bool) if frozen is None else ~np.asarray(frozen, dtype=bool)
    marks = (rng.random((m, n)) < prob) & free[:, None]
    for i in range(n):
        idx = np.flatnonzero(marks[:, i])
        if idx.size > 1:
            out[idx, i] = P[rng.permutation(idx), i]
    return out


class CoSyNe:
    """CoSyNe with an ask/tell interface (fitness maximised).

    ``rows = es.ask()`` returns all ``m`` networks (every generation: permutation makes new combinations);
    ``es.tell(fitness)`` runs selection, crossover, mutation and permutation and advances ``generation``.

    Settings are the keywords of :class:`~plasticrl.optim.settings.CoSyNeSettings` (their defaults too); ``rng`` is a ``numpy.random.Generator`` (or a seed);
    ``key_prefix`` is the config path used in :class:`ConfigError` keys.
    """

    def __init__(
        self,
        n_weights: int,
        rng: np.random.Generator | int,
        segments: Sequence[int] | None = None,
        key_prefix: str = "optimizer",
        **settings,
    ):
        values = defaults(CoSyNeSettings)  # the one definition of CoSyNe's defaults
        unknown = sorted(set(settings) - set(values))
        require(not unknown, f"{key_prefix}.{unknown[0] if unknown else ''}", f"unknown CoSyNe setting; allowed: {sorted(values)}")
        values.update(settings)
        r = values["init_range"]
        values["init_range"] = tuple(r) if isinstance(r, Sequence) and not isinstance(r, str) else r
        self.params = CoSyNeParams(n_weights=n_weights, segments=None if segments is None else tuple(segments), **values)
        self.params.validate(key_prefix)
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        lo, hi = self.params.init_range
        # --- state ---
        self.P = self.rng.uniform(lo, hi, size=(self.params.population, n_weights))
        self.generation = 0
        self.evaluations = 0
        self.best_x = np.full(n_weights, np.nan)
        self.best_f = -np.inf
        self.best_generation = -1
        if self.params.scheme == "cosyne11":  # the release's bookkeeping (never evaluated rows; stagnation)
            self.fresh = np.ones(self.params.population, dtype=bool)
            self.perf: list[float] = []  # phase-best fitness per generation, newest first (the release's perfQ)
            self.phase_best = -np.inf
            self.bursts = 0

    @property
    def population(self) -> int:
        return self.params.population

    def ask(self) -> np.ndarray:
        """All rows (a copy): ``m`` under the JMLR scheme; under cosyne11 ``m`` in the first generation and
        ``1.5 m`` after it."""
        return self.P.copy()

    def tell(self, fitness: np.ndarray, evaluated: np.ndarray | None = None, lamarckian: bool = True) -> None:
        """One generation from the fitness (m,) of the rows returned by :meth:`ask`.

        ``evaluated`` (m, n), for memetic use: the weights that actually earned ``fitness`` (e.g. after a local
        search from each row). The hall of fame records these; with ``lamarckian=True`` they also replace the
        rows before selection, with ``False`` (Baldwinian) the rows stay as they were and only the fitness is
        used.
        """
        p = self.params
        m = self.P.shape[0]
        f = np.asarray(fitness, dtype=float).reshape(-1)
        if f.shape != (m,):
            raise ValueError(f"fitness: expected shape ({m},), got {np.shape(fitness)}")
        f = np.where(np.isnan(f), -np.inf, f)
        phen = self.P if evaluated is None else np.asarray(evaluated, dtype=float)
        if phen.shape != self.P.shape:
            raise ValueError(f"evaluated: expected shape {self.P.shape}, got {phen.shape}")
        # hall of fame
        j = int(np.argmax(f))
        if f[j] > self.best_f:
            self.best_f, self.best_x, self.best_generation = float(f[j]), phen[j].copy(), self.generation
        rows = phen if (evaluated is not None and lamarckian) else self.P
        if p.scheme == "cosyne11":
            self._tell_released(f, rows)
            return
        # 1. rank, best first (stable: ties keep ask order)
        P = rows[np.argsort(-f, kind="stable")].copy()
        # 2. offspring from two distinct random parents each
        k = p.offspring
        pairs = np.stack([self.rng.choice(p.n_parents, size=2, replace=False) for _ in range(k)])
        children = one_point_crossover(P[pairs[:, 0]], P[pairs[:, 1]], p.segment_lengths, self.rng)
        children = cauchy_mutation(children, p.mutation_prob, p.mutation_scale, self.rng)
        # 3. replace the worst rows
        P[m - k:] = children
        # 4. permutation inside each subpopulation
        frozen = np.zeros(m, dtype=bool)
        if p.elitism:
            frozen[0] = True
        if not p.permute_offspring:
            frozen[m - k:] = True
        self.P = permute_subpopulations(P, p.permutation_prob, self.rng, frozen)
        self.generation += 1
        self.evaluations += m

    def _tell_released(self, f: np.ndarray, rows: np.ndarray) -> None:
        """One generation of the released CoSyNE 1.1 (module docstring), after the hall of fame is updated."""
        p, rng = self.params, self.rng
        n_rows, m = rows.shape[0], p.population
        self.generation += 1
        self.evaluations += n_rows
        # evalPop's stagnation rule: the phase best, pushed each generation
        self.phase_best = max(self.phase_best, float(np.max(f)))
        self.perf.insert(0, self.phase_best)
        st = p.stagnation
        if st is not None:
            del self.perf[st:]
            if len(self.perf) >= st and self.phase_best <= self.perf[st - 1]:
                # handleStagnation / burstMutate: every row around the best network; recombination skipped
                self.perf.clear()
                self.P = self.best_x[None, :] + 0.05 * rng.standard_cauchy((n_rows, p.n_weights))
                self.fresh = np.ones(n_rows, dtype=bool)
                self.phase_best = -np.inf
                self.bursts += 1
                return
        # recombine: rank (stable), drop the rows past m, two children per top-quarter member
        P = rows[np.argsort(-f, kind="stable")][:m].copy()
        nb = m // 4
        mates = np.array([rng.integers(nb) if j == 0 else rng.integers(j) for j in range(nb)], dtype=np.int64)
        c1, c2 = one_point_pairs(P[:nb], P[mates], p.segment_lengths, rng)
        children = np.empty((2 * nb, p.n_weights))
        children[0::2], children[1::2] = c1, c2
        P = np.concatenate([P, children], axis=0)
        # mutate every row below the top quarter (survivors and children)
        P[nb:] = cauchy_mutation(P[nb:], p.mutation_prob, p.mutation_scale, rng)
        # getNetworks: the rows never evaluated (the children) stay out of the permutation
        self.fresh = np.zeros(P.shape[0], dtype=bool)
        self.fresh[m:] = True
        self.P = permute_subpopulations(P, p.permutation_prob, rng, self.fresh)

    def run_generation(self, evaluate: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """``tell(evaluate(ask()))``; returns the fitness of the generation's rows (ask order)."""
        f = np.asarray(evaluate(self.ask()), dtype=float)
        self.tell(f)
        return f

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        """Population, counters, hall of fame and generator state (plain arrays / numbers / dict)."""
        return {
            "P": self.P.copy(),
            "generation": int(self.generation),
            "evaluations": int(self.evaluations),
            "best_x": self.best_x.copy(),
            "best_f": float(self.best_f),
            "best_generation": int(self.best_generation),
            "rng_state": self.rng.bit_generator.state,
            **({"fresh": self.fresh.copy(), "perf": np.asarray(self.perf, dtype=float), "phase_best": float(self.phase_best),
                "bursts": int(self.bursts)} if self.params.scheme == "cosyne11" else {}),
        }

    def load_state_dict(self, d: dict) -> None:
        """Restore a :meth:`state_dict` (hyper-parameters come from the constructor, not the state)."""
        P = np.asarray(d["P"], dtype=float)
        released = self.params.scheme == "cosyne11"
        if P.shape[1:] != self.P.shape[1:] or (P.shape[0] != self.P.shape[0] and not released):
            raise ValueError(f"state_dict: population shape {P.shape} differs from {self.P.shape}")
        self.P = P.copy()
        self.generation = int(d["generation"])
        self.evaluations = int(d["evaluations"])
        self.best_x = np.array(d["best_x"], dtype=float)
        self.best_f = float(d["best_f"])
        self.best_generation = int(d["best_generation"])
        self.rng.bit_generator.state = d["rng_state"]
        if released:
            self.fresh = np.asarray(d["fresh"], dtype=bool).copy()
            self.perf = [float(v) for v in np.asarray(d["perf"], dtype=float).reshape(-1)]
            self.phase_best = float(d["phase_best"])
            self.bursts = int(d["bursts"])

