"""Batch (1+1)-CMA-ES with the Cholesky update of the covariance matrix.

**Fitness is maximised.** A candidate is a success, and replaces its parent, when its fitness is at least as
good as the parent's (``f(x') >= f(x)``, ties accepted, NaN never a success). To minimise a function ``g``,
pass ``-g`` or use :func:`minimise`.

References
----------
* C. Igel, T. Suttorp, N. Hansen (2006). *A computational efficient covariance matrix update and a (1+1)-CMA
  for evolution strategies.* GECCO 2006, 453-460. -- ``variant="2006"``: no evolution path; on a success with
  ``p_succ < p_thresh`` the Cholesky factor takes the rank-one step ``C <- (1 - c_cov) C + c_cov (Az)(Az)^T``.
* T. Suttorp, N. Hansen, C. Igel (2009). *Efficient covariance matrix update for variable metric evolution
  strategies.* Machine Learning 75, 167-197. -- ``variant="2009"`` (default): evolution path ``p_c`` and the
  inverse factor ``A^{-1}``, so that the rank-one update along ``p_c`` (which is not of the form ``A z``) stays
  O(n^2).

One instance, per iteration (``x`` parent, ``A`` with ``C = A A^T``)::

    z ~ N(0, I);  y = A z;  x' = x + sigma * y
    s = [f(x') >= f(x)]
    p_succ <- (1 - c_p) p_succ + c_p s
    sigma  <- sigma * exp((p_succ - p_target) / (d (1 - p_target)))
    if s:
        x <- x'
        2006: if p_succ < p_thresh:  C <- (1 - c_cov) C + c_cov y y^T
        2009: if p_succ < p_thresh:  p_c <- (1 - c_c) p_c + sqrt(c_c (2 - c_c)) y;  alpha = 1 - c_cov
              else:                  p_c <- (1 - c_c) p_c;  alpha = 1 - c_cov + c_cov c_c (2 - c_c)
              C <- alpha C + c_cov p_c p_c^T

Each ``C <- alpha C + beta v v^T`` is done on the factors (Suttorp et al. 2009, Theorem 2 / Lemma 1), with
``w = A^{-1} v`` (``w = z`` in the 2006 variant) and ``t = (beta / alpha) |w|^2``::

    A      <- sqrt(alpha) A      + sqrt(alpha) / |w|^2 (sqrt(1 + t) - 1)        v w^T
    A^{-1} <- A^{-1} / sqrt(alpha) - 1 / (sqrt(alpha) |w|^2) (1 - 1/sqrt(1 + t)) w (w^T A^{-1})

written here in the algebraically equal form ``(sqrt(1+t) - 1) / |w|^2 = (beta/alpha) / (sqrt(1+t) + 1)`` that
has no 0/0 when ``p_c = 0``. ``A^{-1}`` is kept in the 2006 variant too (with ``w = z``); it costs O(n^2) and
keeps the state the same for both variants.

Defaults (n = dimension): ``d = 1 + n/2``, ``p_target = 2/11``, ``c_p = 1/12``, ``c_c = 2/(n + 2)``,
``c_cov = 2/(n^2 + 6)``, ``p_thresh = 0.44``; initial ``p_succ = p_target``, ``p_c = 0``, ``A = A^{-1} = I``.
``c_cov = 0`` is allowed and gives the isotropic (1+1)-ES with the same success rule.

Batch
-----
:class:`OnePlusOneCMA` runs ``B`` independent instances in lockstep, so that one :meth:`~OnePlusOneCMA.ask`
yields ``B`` candidates for one parallel fitness call. Every instance owns its own ``numpy.random.Generator``
and draws exactly ``z_k = rng_k.standard_normal(n)`` per iteration, so instance ``k`` of a batch run is the same
trajectory, bit for bit, as a ``B = 1`` run given ``rng_k`` (see :func:`spawn_generators`).

Hyper-parameters live in the frozen :class:`CMAParams`; the state (``x``, ``f``, ``sigma``, ``p_succ``,
``p_c``, ``A``, ``A_inv``, counters, the generators' states) is what :meth:`~OnePlusOneCMA.state_dict` saves.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from plasticrl.errors import ConfigError, require

__all__ = [
    "VARIANTS",
    "CMAParams",
    "OnePlusOneCMA",
    "MinimiseResult",
    "minimise",
    "spawn_generators",
    "rank_one_update",
]

VARIANTS = ("2009", "2006")

RngLike = np.random.Generator | int | np.random.SeedSequence | Sequence[np.random.Generator]


@dataclass(frozen=True)
class CMAParams:
    """Strategy constants of the (1+1)-CMA-ES (hyper-parameters only, no state)."""

    d: float
    p_target: float
    c_p: float
    c_c: float
    c_cov: float
    p_thresh: float

    @classmethod
    def default(cls, n: int, **overrides: float) -> CMAParams:
        """The published defaults for dimension ``n``, with any constant overridden by keyword."""
        base = dict(
            d=1.0 + n / 2.0,
            p_target=2.0 / 11.0,
            c_p=1.0 / 12.0,
            c_c=2.0 / (n + 2.0),
            c_cov=2.0 / (n * n + 6.0),
            p_thresh=0.44,
        )
        unknown = sorted(set(overrides) - set(base))
        if unknown:
            raise ConfigError(f"optimizer.{unknown[0]}", f"unknown (1+1)-CMA-ES constant; allowed: {sorted(base)}")
        base.update({k: float(v) for k, v in overrides.items() if v is not None})
        return cls(**base)

    def validate(self, prefix: str = "optimizer") -> None:
        """Raise :class:`ConfigError` for any constant outside its admissible range."""
        v = asdict(self)
        for name in v:
            require(math.isfinite(v[name]), f"{prefix}.{name}", f"must be a finite number, got {v[name]!r}")
        require(self.d > 0, f"{prefix}.d", f"damping must be > 0, got {self.d!r}")
        require(0 < self.p_target < 1, f"{prefix}.p_target", f"must be in (0, 1), got {self.p_target!r}")
        require(0 < self.c_p <= 1, f"{prefix}.c_p", f"must be in (0, 1], got {self.c_p!r}")
        require(0 < self.c_c <= 1, f"{prefix}.c_c", f"must be in (0, 1], got {self.c_c!r}")
        require(0 <= self.c_cov < 1, f"{prefix}.c_cov", f"must be in [0, 1) (0 = isotropic), got {self.c_cov!r}")
        require(0 < self.p_thresh <= 1, f"{prefix}.p_thresh", f"must be in (0, 1], got {self.p_thresh!r}")


def spawn_generators(seed: int | np.random.SeedSequence, n: int) -> list[np.random.Generator]:
    """``n`` independent generators, child ``k`` of ``SeedSequence(seed)`` feeding generator ``k``."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return [np.random.default_rng(child) for child in ss.spawn(n)]


def _as_generators(rng: RngLike, n: int) -> list[np.random.Generator]:
    """One generator per instance.

    * a sequence of ``n`` generators is used as given (the caller controls every stream);
    * an ``int`` or ``SeedSequence`` is spawned into ``n`` children (:func:`spawn_generators`);
    * a single ``Generator`` gives ``n`` seeds drawn from it (``integers(2**63)``); this advances that
      generator, so a caller that checkpoints it gets the same streams back on resume (``Generator.spawn``
      would not: its spawn counter is not part of ``bit_generator.state``).
    """
    if isinstance(rng, np.random.Generator):
        return [np.random.default_rng(int(s)) for s in rng.integers(0, 2**63, size=n)]
    if isinstance(rng, (int, np.integer, np.random.SeedSequence)):
        return spawn_generators(rng if isinstance(rng, np.random.SeedSequence) else int(rng), n)
    gens = list(rng)
    if len(gens) != n or not all(isinstance(g, np.random.Generator) for g in gens):
        raise ValueError(f"rng: expected a Generator, a seed, or {n} Generators; got {len(gens)} items")
    return gens


def _exp(x: np.ndarray) -> np.ndarray:
    """``exp`` elementwise through the C library (``math.exp``), not ``np.exp``: on a CPU with AVX-512 numpy runs
    its own vector exp, whose last bits differ from libm's, and (1+1)-CMA's step sizes, hence evolution, then
    parted between machines (docs/semantics.md, "Determinism across machines"). numpy's exp elsewhere is libm's."""
    return np.array([math.exp(v) for v in np.ravel(x)], dtype=float).reshape(np.shape(x))


def rank_one_update(
    A: np.ndarray, A_inv: np.ndarray, v: np.ndarray, w: np.ndarray, alpha: np.ndarray | float, beta: float
) -> tuple[np.ndarray, np.ndarray]:
    """Factors of ``C' = alpha C + beta v v^T`` for a batch, given ``C = A A^T`` and ``w = A^{-1} v``.

    Shapes: ``A, A_inv`` (k, n, n); ``v, w`` (k, n); ``alpha`` scalar or (k,). Returns new ``(A', A'^{-1})``
    (Suttorp, Hansen & Igel 2009, Theorem 2 and Lemma 1). Valid for ``w = 0`` (then ``C' = alpha C``).
    """
    alpha = np.broadcast_to(np.asarray(alpha, dtype=float), (A.shape[0],))
    ratio = beta / alpha
    s = np.sqrt(1.0 + ratio * np.einsum("ki,ki->k", w, w))
    ra = np.sqrt(alpha)
    a_coef = ra * ratio / (s + 1.0)  # = sqrt(alpha)/|w|^2 (s - 1)
    i_coef = ratio / (ra * s * (s + 1.0))  # = 1/(sqrt(alpha)|w|^2) (1 - 1/s)
    A_new = ra[:, None, None] * A + a_coef[:, None, None] * (v[:, :, None] * w[:, None, :])
    wA = np.einsum("ki,kij->kj", w, A_inv)
    A_inv_new = A_inv / ra[:, None, None] - i_coef[:, None, None] * (w[:, :, None] * wA[:, None, :])
    return A_new, A_inv_new


class OnePlusOneCMA:
    """``B`` independent (1+1)-CMA-ES instances in lockstep (fitness maximised).

    Parameters
    ----------
    x0 : array (B, n) or (n,)
        Start points (one row per instance).
    f0 : array (B,) or scalar
        Their fitness (already evaluated; ``-inf`` makes the first candidate always accepted).
    sigma0 : float or array (B,)
        Initial step size(s), > 0.
    rng : Generator, seed, SeedSequence, or sequence of B Generators
        See :func:`_as_generators`. Pass ``B`` generators to control each instance's stream.
    variant : ``"2009"`` (default, with evolution path and ``A^{-1}``) or ``"2006"``.
    key_prefix : config path used in :class:`ConfigError` keys (``optimizer.sigma0`` ...).
    **constants : ``d``, ``p_target``, ``c_p``, ``c_c``, ``c_cov``, ``p_thresh`` overriding the defaults.

    Use: ``X = es.ask()`` -> evaluate every row -> ``es.tell(fitness)``. Calling :meth:`ask` again before
    :meth:`tell` returns the same pending candidates.
    """

    def __init__(
        self,
        x0: np.ndarray,
        f0: np.ndarray | float,
        sigma0: float | np.ndarray,
        rng: RngLike,
        variant: str = "2009",
        key_prefix: str = "optimizer",
        **constants: float,
    ):
        x0 = np.array(x0, dtype=float, ndmin=2)
        if x0.ndim != 2 or x0.shape[1] < 1 or x0.shape[0] < 1:
            raise ValueError(f"x0: expected shape (B, n) with B, n >= 1, got {x0.shape}")
        B, n = x0.shape
        require(variant in VARIANTS, f"{key_prefix}.variant", f"must be one of {VARIANTS}, got {variant!r}")
        sig = np.array(np.broadcast_to(np.asarray(sigma0, dtype=float), (B,)))
        require(
            bool(np.all(np.isfinite(sig) & (sig > 0))),
            f"{key_prefix}.sigma0",
            f"initial step size must be a finite number > 0, got {sigma0!r}",
        )
        self.params = CMAParams.default(n, **constants)
        self.params.validate(key_prefix)
        self.variant = variant
        self.B, self.n = B, n
        self._rngs = _as_generators(rng, B)
        # --- state ---
        self.x = x0.copy()
        self.f = np.array(np.broadcast_to(np.asarray(f0, dtype=float), (B,)))
        self.sigma = sig
        self.p_succ = np.full(B, self.params.p_target)
        self.p_c = np.zeros((B, n))
        self.A = np.broadcast_to(np.eye(n), (B, n, n)).copy()
        self.A_inv = self.A.copy()
        self.iteration = 0  # completed tell() calls
        self.evaluations = 0  # candidates told, per instance (excludes the evaluation of x0)
        self._z: np.ndarray | None = None

    # ------------------------------------------------------------------ ask / tell
    def _pending(self) -> tuple[np.ndarray, np.ndarray]:
        """Pending ``(y = A z, candidates)`` for the stored ``z``."""
        y = np.einsum("kij,kj->ki", self.A, self._z)
        return y, self.x + self.sigma[:, None] * y

    def ask(self) -> np.ndarray:
        """One candidate per instance, shape (B, n)."""
        if self._z is None:
            self._z = np.stack([g.standard_normal(self.n) for g in self._rngs])
        return self._pending()[1]

    def tell(self, fitness: np.ndarray) -> np.ndarray:
        """Feed the fitness of the candidates from :meth:`ask`; returns the success mask (B,)."""
        if self._z is None:
            raise RuntimeError("tell() called without a pending ask()")
        f_new = np.asarray(fitness, dtype=float).reshape(-1)
        if f_new.shape != (self.B,):
            raise ValueError(f"fitness: expected shape ({self.B},), got {np.shape(fitness)}")
        P = self.params
        z = self._z
        y, cand = self._pending()
        success = f_new >= self.f  # NaN -> False
        self.p_succ = (1.0 - P.c_p) * self.p_succ + P.c_p * success
        self.sigma = self.sigma * _exp((self.p_succ - P.p_target) / (P.d * (1.0 - P.p_target)))
        idx = np.flatnonzero(success)
        if idx.size:
            self.x[idx] = cand[idx]
            self.f[idx] = f_new[idx]
            low = self.p_succ[idx] < P.p_thresh
            if self.variant == "2006":
                k = idx[low]
                v, w, alpha = y[k], z[k], 1.0 - P.c_cov
            else:
                k = idx
                self.p_c[k] = (1.0 - P.c_c) * self.p_c[k] + (
                    np.where(low, math.sqrt(P.c_c * (2.0 - P.c_c)), 0.0)[:, None] * y[k]
                )
                alpha = np.where(low, 1.0 - P.c_cov, 1.0 - P.c_cov + P.c_cov * P.c_c * (2.0 - P.c_c))
                v = self.p_c[k]
                w = np.einsum("kij,kj->ki", self.A_inv[k], v)
            if k.size:
                self.A[k], self.A_inv[k] = rank_one_update(self.A[k], self.A_inv[k], v, w, alpha, P.c_cov)
        self._z = None
        self.iteration += 1
        self.evaluations += 1
        return success

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        """The full state as plain numpy arrays, ints, a string and the generators' state dicts."""
        return {
            "variant": self.variant,
            "x": self.x.copy(),
            "f": self.f.copy(),
            "sigma": self.sigma.copy(),
            "p_succ": self.p_succ.copy(),
            "p_c": self.p_c.copy(),
            "A": self.A.copy(),
            "A_inv": self.A_inv.copy(),
            "iteration": int(self.iteration),
            "evaluations": int(self.evaluations),
            "pending_z": np.empty((0, self.n)) if self._z is None else self._z.copy(),
            "rng_states": [g.bit_generator.state for g in self._rngs],
        }

    def load_state_dict(self, d: dict) -> None:
        """Restore a :meth:`state_dict` into an object built with the same ``B``, ``n`` (hyper-parameters
        are not part of the state: they come from the constructor)."""
        x = np.asarray(d["x"], dtype=float)
        if x.shape != (self.B, self.n) or len(d["rng_states"]) != self.B:
            raise ValueError(f"state_dict: shape {x.shape} does not match this optimiser's ({self.B}, {self.n})")
        if d["variant"] != self.variant:
            raise ValueError(f"state_dict: variant {d['variant']!r} differs from {self.variant!r}")
        self.x = x.copy()
        for name in ("f", "sigma", "p_succ", "p_c", "A", "A_inv"):
            setattr(self, name, np.array(d[name], dtype=float))
        self.iteration = int(d["iteration"])
        self.evaluations = int(d["evaluations"])
        pz = np.asarray(d["pending_z"], dtype=float)
        self._z = pz.copy() if pz.shape[0] else None
        for g, s in zip(self._rngs, d["rng_states"]):
            g.bit_generator.state = s


@dataclass
class MinimiseResult:
    """Outcome of :func:`minimise`. ``f`` holds the minimised values ``fun(x)`` (not the negated fitness)."""

    x: np.ndarray  # (B, n) best points
    f: np.ndarray  # (B,) fun at the best points
    evaluations: int  # per instance, including the evaluation of x0
    evals_to_target: np.ndarray  # (B,) evaluations (incl. x0's) until fun <= target; -1 if never
    sigma: np.ndarray  # (B,) final step sizes


def minimise(
    fun: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    sigma0: float,
    iterations: int,
    rng: RngLike,
    target: float | None = None,
    variant: str = "2009",
    **constants: float,
) -> MinimiseResult:
    """Minimise a vectorised ``fun(X[B, n]) -> values[B]`` with a batch (1+1)-CMA-ES (on fitness ``-fun``).

    Runs at most ``iterations`` iterations; with ``target`` it stops once every instance has
    ``fun <= target``. ``x0`` of shape (n,) runs one instance.
    """
    require(
        isinstance(iterations, (int, np.integer)) and iterations >= 1,
        "optimizer.iterations",
        f"must be an integer >= 1, got {iterations!r}",
    )
    x0 = np.array(x0, dtype=float, ndmin=2)
    g0 = np.asarray(fun(x0), dtype=float).reshape(-1)
    es = OnePlusOneCMA(x0, -g0, sigma0, rng, variant=variant, **constants)
    hit = np.where(g0 <= target, 1, -1) if target is not None else np.full(es.B, -1)
    for it in range(1, iterations + 1):
        es.tell(-np.asarray(fun(es.ask()), dtype=float).reshape(-1))
        if target is not None:
            hit[(hit < 0) & (-es.f <= target)] = it + 1
            if np.all(hit > 0):
                break
    return MinimiseResult(x=es.x.copy(), f=-es.f, evaluations=es.evaluations + 1, evals_to_target=hit, sigma=es.sigma)
