"""``optimizer=cmaes``: full CMA-ES through pycma, with the ask/tell and checkpoint interface of CoSyNe.

**Fitness is maximised** in plasticrl; pycma minimises. The one place that converts is :meth:`CMAES.tell`,
which hands pycma ``-fitness`` (NaN, a failed evaluation, becomes ``+inf``: pycma's worst). Everything the
wrapper returns or records (``best_f``, :meth:`run_generation`'s fitness, the stored fitness log) is plasticrl's
maximised fitness.

References: N. Hansen & A. Ostermeier (2001). *Completely derandomized self-adaptation in evolution
strategies.* Evolutionary Computation 9(2), 159-195; N. Hansen (2016), *The CMA Evolution Strategy: A Tutorial*
(arXiv:1604.00772). The implementation is Hansen's own ``cma`` package (pycma, ``cma.CMAEvolutionStrategy``),
not a re-implementation; this module only drives it. The field's baseline for evolved plasticity (issue 22:
Najarro & Risi 2020 and EvoJAX evolve ABCD Hebbian coefficients with it or with OpenAI-ES); the reproduced
paper's own optimisers are CoSyNe and CMA-CoSyNe (Section 3.3).

Settings (:class:`~plasticrl.optim.settings.CMAESSettings`): ``population`` (pycma's ``popsize``; ``null`` is
pycma's default ``4 + floor(3 ln n)``), ``sigma0`` (0.5: a quarter of the width of ``init_range``, as pycma's
documentation advises for the initial step size), ``x0`` (the initial mean: ``center`` of ``init_range``, the
default, as pycma advises; ``uniform`` one draw from it; ``normal`` one draw from N(0, I)), and ``options``,
further pycma options (``cma.CMAOptions``; those the wrapper owns are refused).

Randomness. pycma draws its samples from numpy's *global* RandomState (its ``randn`` option defaults to
``np.random.randn``) and its ``seed`` option calls ``np.random.seed(seed)`` in the constructor (seed 0 or
``time`` would mean a seed from the clock). The wrapper draws a seed in ``1 .. 2**32 - 1`` from plasticrl's
generator, and every call into pycma (construction, ``ask``, ``tell``) runs inside :meth:`CMAES._pycma`, which
swaps in the strategy's own copy of the global RandomState state and restores the caller's afterwards. So the
caller's global stream is left as it was, nothing else that uses ``np.random`` can perturb the strategy, and
the strategy's samples depend on the seed alone: exactly what ``cma.CMAEvolutionStrategy(x0, sigma0,
{'seed': seed, ...})`` driven directly gives (tested).

Checkpoints without pickle. A ``CMAEvolutionStrategy`` is not plain data, so :meth:`CMAES.state_dict` stores
what regenerates it: the seed, ``x0``, and the fitness of every generation told so far (a ``(generations,
population)`` array). :meth:`CMAES.load_state_dict` builds a fresh strategy with the same options and seed and
replays the run: for each stored generation ``ask()`` then ``tell(stored fitness)``. pycma is deterministic given
its RNG stream and the told values, so the replay lands on the same state; the stored mean and step size after
the last generation are compared bit for bit, and a mismatch (another pycma version, say) is refused with a
one-line error rather than resumed differently. The hall of fame is recomputed during the replay. The cost is
one pycma update per stored generation (milliseconds).

Every ``ask()`` returns all ``population`` candidates of the generation; a repeated ``ask()`` before ``tell``
returns the same ones. pycma's stopping criteria (``es.stop()``) are not consulted: the run lasts
``evolution.generations``, as for CoSyNe.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import contextmanager

import numpy as np

from plasticrl.errors import ConfigError, require

from plasticrl.optim.settings import CMAESSettings, X0_CHOICES, check_choice, check_int, check_number, check_range, initial_point, merged

__all__ = ["CMAES", "import_cma", "OWNED_OPTIONS"]

#: pycma options the wrapper sets itself (population, seed, the RNG, and silence: no output files, no prints).
OWNED_OPTIONS = ("popsize", "seed", "randn", "verbose", "verb_log", "verb_disp", "verb_plot", "verb_filenameprefix")


def import_cma(key: str = "optimizer.name"):
    """The ``cma`` module, or a one-line ConfigError saying how to install it."""
    try:
        import cma
    except ImportError:
        raise ConfigError(key, "'cmaes' needs the cma package (pycma): pip install cma") from None
    return cma


class CMAES:
    """CMA-ES (pycma) with plasticrl's ask/tell interface; fitness maximised.

    ``n_weights``: dimension; ``rng``: a ``numpy.random.Generator`` (or a seed) from which the pycma seed and,
    for ``x0`` = uniform / normal, the initial mean are drawn; settings: the keywords of
    :class:`~plasticrl.optim.settings.CMAESSettings`.
    """

    def __init__(self, n_weights: int, rng: np.random.Generator | int, key_prefix: str = "optimizer", **settings):
        values = merged(CMAESSettings, settings, key_prefix, "CMA-ES")
        self.key_prefix = key_prefix
        self.cma = import_cma(f"{key_prefix}.name")
        self.n_weights = check_int(n_weights, f"{key_prefix}.n_weights", 1)
        pop = values["population"]
        self.popsize = None if pop is None else check_int(pop, f"{key_prefix}.population", 2)
        self.sigma0 = check_number(values["sigma0"], f"{key_prefix}.sigma0")
        x0_kind = check_choice(values["x0"], f"{key_prefix}.x0", X0_CHOICES)
        init_range = check_range(values["init_range"], f"{key_prefix}.init_range")
        extra = dict(values["options"] or {})
        known = self.cma.CMAOptions()
        for k in extra:
            require(k in known and k not in OWNED_OPTIONS, f"{key_prefix}.options.{k}",
                    f"not a pycma option (cma.CMAOptions()), or one the wrapper sets: {list(OWNED_OPTIONS)}")
        self.extra_options = extra
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        self.seed = int(self.rng.integers(1, 2**32 - 1))  # pycma: seed 0 would mean "from the clock"
        self.x0 = initial_point(x0_kind, init_range, self.n_weights, self.rng)
        self._start()

    # ------------------------------------------------------------------ pycma, isolated
    def _options(self) -> dict:
        opts = dict(self.extra_options)
        opts.update(seed=self.seed, verbose=-9, verb_log=0, verb_disp=0, verb_plot=0)
        if self.popsize is not None:
            opts["popsize"] = self.popsize
        return opts

    @contextmanager
    def _pycma(self):
        """numpy's global RandomState holds the strategy's stream while pycma runs, the caller's otherwise."""
        outer = np.random.get_state()
        if self._np_state is not None:
            np.random.set_state(self._np_state)
        try:
            yield
        finally:
            self._np_state = np.random.get_state()
            np.random.set_state(outer)

    def _start(self) -> None:
        self._np_state = None  # the constructor seeds it (np.random.seed(seed))
        with self._pycma():
            try:
                self.es = self.cma.CMAEvolutionStrategy(self.x0.copy(), self.sigma0, self._options())
            except ValueError as err:
                raise ConfigError(f"{self.key_prefix}.options", f"pycma refused the options: {err}") from None
        self.population = int(self.es.popsize)
        self._pending: list | None = None
        self._fitness: list[np.ndarray] = []  # every generation's maximised fitness, in ask order
        self.evaluations = 0
        self.best_x = np.full(self.n_weights, np.nan)
        self.best_f = -np.inf
        self.best_generation = -1

    # ------------------------------------------------------------------ ask / tell
    @property
    def generation(self) -> int:
        return len(self._fitness)

    def ask(self) -> np.ndarray:
        """The generation's ``population`` candidates, shape (population, n); the same until :meth:`tell`."""
        if self._pending is None:
            with self._pycma():
                self._pending = self.es.ask()
        return np.array(self._pending, dtype=float)

    def tell(self, fitness: np.ndarray) -> None:
        """The maximised fitness (population,) of the candidates from :meth:`ask`; pycma is told its negative."""
        if self._pending is None:
            raise RuntimeError("tell() called without a pending ask()")
        f = np.asarray(fitness, dtype=float).reshape(-1)
        if f.shape != (self.population,):
            raise ValueError(f"fitness: expected shape ({self.population},), got {np.shape(fitness)}")
        ranked = np.where(np.isnan(f), -np.inf, f)
        j = int(np.argmax(ranked))
        if ranked[j] > self.best_f:
            self.best_f, self.best_x, self.best_generation = float(ranked[j]), np.array(self._pending[j]), self.generation
        with self._pycma():
            self.es.tell(self._pending, [float(-v) for v in ranked])  # the one negation: pycma minimises
        self._pending = None
        self._fitness.append(f.copy())
        self.evaluations += f.size

    def run_generation(self, evaluate: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """``tell(evaluate(ask()))``; returns the fitness of the generation's candidates (ask order)."""
        f = np.asarray(evaluate(self.ask()), dtype=float)
        self.tell(f)
        return f

    @property
    def mean(self) -> np.ndarray:
        """The distribution's mean (pycma's ``es.mean``)."""
        return np.array(self.es.mean, dtype=float)

    @property
    def sigma(self) -> float:
        return float(self.es.sigma)

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict:
        """Plain data that regenerates the strategy: seed, x0, every generation's fitness, and a check."""
        return {
            "seed": int(self.seed),
            "x0": self.x0.copy(),
            "fitness": np.array(self._fitness, dtype=float).reshape(len(self._fitness), self.population),
            "mean": self.mean,
            "sigma": self.sigma,
            "cma_version": str(self.cma.__version__),
        }

    def load_state_dict(self, d: dict) -> None:
        """Rebuild the strategy from its seed and replay every stored generation (ask, tell the stored fitness).

        Refuses (ConfigError ``checkpoint``) a state whose replay does not land on the stored mean and step size.
        """
        F = np.asarray(d["fitness"], dtype=float)
        if F.ndim != 2 or (F.size and F.shape[1] != self.population):
            raise ValueError(f"state_dict: fitness log of shape {F.shape}, population {self.population}")
        self.seed = int(d["seed"])
        self.x0 = np.array(d["x0"], dtype=float)
        self._start()
        for f in F:
            self.ask()
            self.tell(f)
        same = np.array_equal(self.mean, np.asarray(d["mean"], dtype=float)) and self.sigma == float(d["sigma"])
        if not same:
            raise ConfigError("checkpoint", f"replaying {F.shape[0]} generations with cma {self.cma.__version__} does not "
                              f"reproduce the saved CMA-ES state (saved with cma {d.get('cma_version')}); delete the "
                              "checkpoint to start over")
