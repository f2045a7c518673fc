"""CMA-CoSyNe: CoSyNe with a (1+1)-CMA-ES local search in place of each fitness evaluation.

**Fitness is maximised.**

The reproduced paper (Section 3.3) builds this memetic algorithm from CoSyNe (Gomez, Schmidhuber &
Miikkulainen 2008, JMLR 9; :mod:`plasticrl.optim.cosyne`) for global search and the (1+1)-CMA-ES (Suttorp,
Hansen & Igel 2009, Machine Learning 75; :mod:`plasticrl.optim.cmaes`) for local search: "it works by simply
replacing each fitness evaluation with some iterations of the (1+1)-CMA-ES". It was used for pole balancing
with ``cma_iterations = 20`` and ``cma_sigma = 1.0`` (population 80, mutation probability and scale 0.4).

One generation, all ``m`` rows in lockstep (one batch fitness call per step, ``B = m``):

1. evaluate the ``m`` rows themselves (the CMA-ES needs its parent's fitness; the paper is silent on this, so
   each individual costs ``1 + cma_iterations`` evaluations);
2. ``cma_iterations`` iterations of a batch (1+1)-CMA-ES started at the rows with step size ``cma_sigma`` and
   ``A = I`` (a fresh local search every generation; every instance gets its own generator, seeded from the
   optimiser's generator);
3. the rows' fitness is the fitness of the best point found (the elitist (1+1) parent), and CoSyNe's
   selection/recombination/permutation step follows.

``lamarckian=True`` (default): the improved weights are written back into the subpopulations before
selection. The paper gives the local search's purpose as "improving the speed of evolution and the
performance of the solutions", i.e. improving the solutions themselves; with the Baldwinian choice
(``False``, only the fitness is kept) the improvement found by the local search is thrown away every
generation and the genotypes never get better than CoSyNe alone makes them. The hall of fame always stores the
weights that earned the recorded fitness (the improved ones), in both modes.

Evaluations are counted in :attr:`CMACoSyNe.evaluations` (all fitness calls, ``m (1 + cma_iterations)`` per
generation). With a noisy fitness the elitist local search reports the maximum of several noisy evaluations,
a bias the paper's protocol shares.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from plasticrl.errors import require

from plasticrl.optim.cmaes import VARIANTS, CMAParams, OnePlusOneCMA, RngLike
from plasticrl.optim.cosyne import CoSyNe
from plasticrl.optim.settings import CMACoSyNeSettings, defaults

__all__ = ["LocalSearchResult", "cma_local_search", "CMACoSyNe"]


def _validate_local(iterations, sigma, variant, prefix: str) -> None:
    require(
        isinstance(iterations, (int, np.integer)) and not isinstance(iterations, bool) and iterations >= 1,
        f"{prefix}.cma_iterations",
        f"must be an integer >= 1, got {iterations!r}",
    )
    require(
        isinstance(sigma, (int, float, np.number)) and np.isfinite(sigma) and sigma > 0,
        f"{prefix}.cma_sigma",
        f"initial CMA-ES step size must be a finite number > 0, got {sigma!r}",
    )
    require(variant in VARIANTS, f"{prefix}.cma_variant", f"must be one of {VARIANTS}, got {variant!r}")


@dataclass
class LocalSearchResult:
    x: np.ndarray  # (B, n) best point of each instance
    f: np.ndarray  # (B,) its fitness
    evaluations: int  # fitness evaluations used, all instances together


def cma_local_search(
    X: np.ndarray,
    evaluate: Callable[[np.ndarray], np.ndarray],
    rng: RngLike,
    iterations: int = 20,
    sigma: float = 1.0,
    f0: np.ndarray | None = None,
    variant: str = "2009",
    key_prefix: str = "optimizer",
    **constants: float,
) -> LocalSearchResult:
    """Improve every row of ``X`` (B, n) with ``iterations`` steps of a batch (1+1)-CMA-ES (maximising).

    ``evaluate(X[B, n]) -> f[B]`` is called once per iteration on all rows (plus once on ``X`` itself unless
    its fitness ``f0`` is given).
    """
    _validate_local(iterations, sigma, variant, key_prefix)
    X = np.array(X, dtype=float, ndmin=2)
    used = 0
    if f0 is None:
        f0 = np.asarray(evaluate(X), dtype=float)
        used += X.shape[0]
    es = OnePlusOneCMA(X, f0, sigma, rng, variant=variant, key_prefix=key_prefix, **constants)
    for _ in range(iterations):
        es.tell(evaluate(es.ask()))
    return LocalSearchResult(x=es.x.copy(), f=es.f.copy(), evaluations=used + es.B * es.iteration)


class CMACoSyNe:
    """CoSyNe whose fitness evaluation is a short (1+1)-CMA-ES run from each row (fitness maximised).

    The ask/tell loop is the same as for :class:`~plasticrl.optim.cosyne.CoSyNe`, but one generation takes
    ``1 + cma_iterations`` ask/tell rounds of ``m`` rows each; :attr:`generation` advances on the last one
    (:attr:`last_fitness` then holds that generation's fitness). :meth:`run_generation` does one generation
    with a batch fitness function.

    Settings (defaults in :class:`~plasticrl.optim.settings.CMACoSyNeSettings`): ``cma_iterations``,
    ``cma_sigma``, ``lamarckian``, ``cma_variant`` and every :class:`~plasticrl.optim.cosyne.CoSyNe`
    keyword (``population``, ``mutation_prob`` ...); ``cma_constants`` overrides the (1+1)-CMA-ES constants.
    """

    def __init__(
        self,
        n_weights: int,
        rng: np.random.Generator | int,
        cma_constants: dict | None = None,
        key_prefix: str = "optimizer",
        **settings,
    ):
        values = defaults(CMACoSyNeSettings)  # the one definition of CMA-CoSyNe's defaults
        unknown = sorted(set(settings) - set(values) - {"segments"})
        require(not unknown, f"{key_prefix}.{unknown[0] if unknown else ''}", f"unknown CMA-CoSyNe setting; allowed: {sorted(values)}")
        values.update(settings)
        cma_iterations, cma_sigma = values.pop("cma_iterations"), values.pop("cma_sigma")
        lamarckian, cma_variant = values.pop("lamarckian"), values.pop("cma_variant")
        cosyne_kwargs = values
        _validate_local(cma_iterations, cma_sigma, cma_variant, key_prefix)
        require(isinstance(lamarckian, (bool, np.bool_)), f"{key_prefix}.lamarckian",
                f"must be true or false, got {lamarckian!r}")
        self.cosyne = CoSyNe(n_weights, rng, key_prefix=key_prefix, **cosyne_kwargs)
        constants = dict(cma_constants or {})
        CMAParams.default(n_weights, **constants).validate(key_prefix)
        self.cma_iterations = int(cma_iterations)
        self.cma_sigma = float(cma_sigma)
        self.lamarckian = bool(lamarckian)
        self.cma_variant = cma_variant
        self.cma_constants = constants
        # --- state ---
        self.evaluations = 0
        self.last_fitness: np.ndarray | None = None
        self._start: np.ndarray | None = None  # rows of the generation in progress
        self._es: OnePlusOneCMA | None = None  # its local search (None: rows not yet evaluated)

    # read-through views of the CoSyNe state
    @property
    def generation(self) -> int:
        return self.cosyne.generation

    @property
    def best_x(self) -> np.ndarray:
        return self.cosyne.best_x

    @property
    def best_f(self) -> float:
        return self.cosyne.best_f

    @property
    def P(self) -> np.ndarray:
        return self.cosyne.P

    def _new_search(self, f0: np.ndarray) -> OnePlusOneCMA:
        # The CMA-ES streams are seeded from CoSyNe's generator, so one generator state checkpoints both.
        return OnePlusOneCMA(self._start, f0, self.cma_sigma, self.cosyne.rng, variant=self.cma_variant,
                             **self.cma_constants)

    def ask(self) -> np.ndarray:
        """The ``m`` points to evaluate next: the rows themselves, then the CMA-ES candidates."""
        if self._start is None:
            self._start = self.cosyne.ask()
        return self._start.copy() if self._es is None else self._es.ask()

    def tell(self, fitness: np.ndarray) -> None:
        """Fitness (m,) of the points from :meth:`ask`; the last round of a generation runs CoSyNe's step."""
        if self._start is None:
            raise RuntimeError("tell() called without a pending ask()")
        f = np.asarray(fitness, dtype=float).reshape(-1)
        if self._es is None:
            self._es = self._new_search(f)
        else:
            self._es.tell(f)
        self.evaluations += f.size
        if self._es.iteration == self.cma_iterations:
            es, self._es, self._start = self._es, None, None
            self.last_fitness = es.f.copy()
            self.cosyne.tell(es.f, evaluated=es.x, lamarckian=self.lamarckian)

    def run_generation(self, evaluate: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """One whole generation with ``evaluate(X[m, n]) -> f[m]``; returns the rows' (improved) fitness."""
        g = self.generation
        while self.generation == g:
            self.tell(evaluate(self.ask()))
        return self.last_fitness

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        """CoSyNe's state plus the generation in progress (its start rows and local-search state)."""
        n = self.cosyne.params.n_weights
        return {
            "cosyne": self.cosyne.state_dict(),
            "evaluations": int(self.evaluations),
            "last_fitness": np.empty(0) if self.last_fitness is None else self.last_fitness.copy(),
            "start": np.empty((0, n)) if self._start is None else self._start.copy(),
            "cma": {} if self._es is None else self._es.state_dict(),
        }

    def load_state_dict(self, d: dict) -> None:
        """Restore a :meth:`state_dict` (hyper-parameters come from the constructor)."""
        self.cosyne.load_state_dict(d["cosyne"])
        self.evaluations = int(d["evaluations"])
        lf = np.asarray(d["last_fitness"], dtype=float)
        self.last_fitness = lf.copy() if lf.size else None
        start = np.asarray(d["start"], dtype=float)
        self._start = start.copy() if start.shape[0] else None
        self._es = None
        if d["cma"]:
            cma_state = d["cma"]
            self._es = OnePlusOneCMA(
                self._start, cma_state["f"], self.cma_sigma,
                [np.random.default_rng() for _ in range(self._start.shape[0])],
                variant=self.cma_variant, **self.cma_constants,
            )
            self._es.load_state_dict(cma_state)

