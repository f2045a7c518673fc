"""``optimizer=openai_es``: the natural-evolution-strategy of Salimans et al. (2017), as the field evolves
Hebbian coefficients with it, with the ask/tell and checkpoint interface of CoSyNe. **Fitness is maximised.**

References: T. Salimans, J. Ho, X. Chen, S. Sidor, I. Sutskever (2017). *Evolution strategies as a scalable
alternative to reinforcement learning.* arXiv:1703.03864 (Algorithm 2, mirrored sampling, fitness shaping by
centred ranks, Adam; code: github.com/openai/evolution-strategies-starter). E. Najarro & S. Risi (2020).
*Meta-learning through Hebbian plasticity in random networks.* NeurIPS 2020 (code:
github.com/enajx/HebbianMetaLearning, ``evolution_strategy_hebb.py`` and ``train_hebb.py``, whose published
settings are the defaults here, except the update: that code takes a plain gradient step, Salimans et al. and issue
22 use Adam, the default). The reproduced paper itself uses CoSyNe / CMA-CoSyNe (Section 3.3); this is
issue 22's field baseline.

One generation, ``N = population`` (even), mean ``theta``, step ``sigma``:

1. ``N/2`` directions ``eps_k ~ N(0, I)``; the candidates are ``theta + sigma eps_k`` and ``theta - sigma eps_k``,
   in the order ``+eps_1, -eps_1, +eps_2, -eps_2, ...`` (HebbianMetaLearning's ``_get_population``), so each
   antithetic pair sums to ``2 theta``;
2. the shaped fitness: ``F_i - weight_decay * mean(x_i^2)`` (HebbianMetaLearning's ``worker_process_hebb``
   adds ``-0.01 mean(coeffs^2)`` to every reward before ranking), then centred ranks in ``[-0.5, 0.5]``
   (:func:`centred_ranks`; ties share their mean rank, where the published codes rank ties by sample index), then
   standardised to unit variance (HebbianMetaLearning's ``_update_coeffs``; a generation of equal shaped fitness
   gives zeros: no step);
3. the gradient estimate ``g = (1 / (N sigma)) sum_i z_i eps_i`` (``eps_i`` the signed direction of candidate i);
4. ``update=adam`` (default; Salimans et al.): ``theta += a m / (sqrt(v) + adam_epsilon)`` with Adam's moments
   of ``g`` and the bias-corrected step ``a = learning_rate sqrt(1 - beta2^t) / (1 - beta1^t)`` (es-starter's
   ``optimizers.Adam``, ascent); ``update=sgd``: ``theta += learning_rate g`` (HebbianMetaLearning);
5. decays (HebbianMetaLearning): ``learning_rate *= learning_rate_decay`` while ``learning_rate >
   learning_rate_min`` (default decay 1.0: none), ``sigma *= sigma_decay`` while ``sigma > sigma_min``.

``x0`` (the initial mean): ``normal`` N(0, I), HebbianMetaLearning's default ``--distribution normal``;
``uniform`` / ``center`` over ``init_range``. HebbianMetaLearning's exact run is ``optimizer.update=sgd
optimizer.learning_rate=0.2 optimizer.learning_rate_decay=0.995`` (docs/semantics.md). Arithmetic is float64
(HebbianMetaLearning casts to float32).

The mean itself is never evaluated; the hall of fame (``best_x``, ``best_f``) keeps the best candidate
evaluated. All randomness comes from the optimiser's own ``numpy.random.Generator`` (seeded from plasticrl's
seed; no global RNG); the next generation's directions are drawn at the end of :meth:`OpenAIES.tell` (and in
the constructor), so :meth:`OpenAIES.ask` is a pure function of the state and :meth:`OpenAIES.state_dict` is
plain arrays and numbers.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.stats import rankdata

from plasticrl.optim.settings import (OpenAIESSettings, X0_CHOICES, check_choice, check_int, check_number, check_range,
                       initial_point, merged)

__all__ = ["OpenAIES", "centred_ranks", "UPDATES"]

UPDATES = ("adam", "sgd")


def centred_ranks(x: np.ndarray) -> np.ndarray:
    """Ranks of ``x`` mapped linearly onto ``[-0.5, 0.5]`` (lowest -0.5, highest 0.5); ties share their mean.

    For distinct values this is Salimans et al.'s ``compute_centered_ranks``, ``rank / (N - 1) - 0.5``.
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    if x.size < 2:
        return np.zeros_like(x)
    return (rankdata(x, method="average") - 1.0) / (x.size - 1) - 0.5


class OpenAIES:
    """OpenAI-ES with ask/tell (fitness maximised); settings: :class:`~plasticrl.optim.settings.OpenAIESSettings`."""

    def __init__(self, n_weights: int, rng: np.random.Generator | int, key_prefix: str = "optimizer", **settings):
        v = merged(OpenAIESSettings, settings, key_prefix, "OpenAI-ES")
        k = key_prefix
        self.n_weights = check_int(n_weights, f"{k}.n_weights", 1)
        self.population = check_int(v["population"], f"{k}.population", 2, even=True)
        self.sigma = check_number(v["sigma"], f"{k}.sigma")
        self.sigma_decay = check_number(v["sigma_decay"], f"{k}.sigma_decay", 0.0, 1.0, closed="high")
        self.sigma_min = check_number(v["sigma_min"], f"{k}.sigma_min", 0.0, closed="low")
        self.update = check_choice(v["update"], f"{k}.update", UPDATES)
        self.learning_rate = check_number(v["learning_rate"], f"{k}.learning_rate")
        self.learning_rate_decay = check_number(v["learning_rate_decay"], f"{k}.learning_rate_decay", 0.0, 1.0, closed="high")
        self.learning_rate_min = check_number(v["learning_rate_min"], f"{k}.learning_rate_min", 0.0, closed="low")
        self.beta1 = check_number(v["adam_beta1"], f"{k}.adam_beta1", 0.0, 1.0, closed="low")
        self.beta2 = check_number(v["adam_beta2"], f"{k}.adam_beta2", 0.0, 1.0, closed="low")
        self.adam_epsilon = check_number(v["adam_epsilon"], f"{k}.adam_epsilon")
        self.weight_decay = check_number(v["weight_decay"], f"{k}.weight_decay", 0.0, closed="low")
        x0_kind = check_choice(v["x0"], f"{k}.x0", X0_CHOICES)
        init_range = check_range(v["init_range"], f"{k}.init_range")
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        # --- state ---
        self.mean = initial_point(x0_kind, init_range, self.n_weights, self.rng)
        self.m = np.zeros(self.n_weights)
        self.v = np.zeros(self.n_weights)
        self.t = 0  # Adam steps taken
        self.eps = self._draw()
        self.generation = 0
        self.evaluations = 0
        self.best_x = np.full(self.n_weights, np.nan)
        self.best_f = -np.inf
        self.best_generation = -1

    def _draw(self) -> np.ndarray:
        return self.rng.standard_normal((self.population // 2, self.n_weights))

    def directions(self) -> np.ndarray:
        """The signed unit directions of the candidates, ``(population, n)``: ``+eps_1, -eps_1, +eps_2, ...``."""
        E = np.empty((self.population, self.n_weights))
        E[0::2], E[1::2] = self.eps, -self.eps
        return E

    def ask(self) -> np.ndarray:
        """The generation's candidates ``mean + sigma * directions()``, shape (population, n)."""
        return self.mean + self.sigma * self.directions()

    def shaped(self, fitness: np.ndarray, X: np.ndarray) -> np.ndarray:
        """Step 2: penalised fitness -> centred ranks -> unit variance (zeros when all are equal)."""
        f = np.where(np.isnan(fitness), -np.inf, fitness) - self.weight_decay * np.mean(X**2, axis=1)
        c = centred_ranks(f)
        sd = c.std()
        return (c - c.mean()) / sd if sd > 0 else np.zeros_like(c)

    def tell(self, fitness: np.ndarray) -> None:
        """One update of the mean from the maximised fitness (population,) of :meth:`ask`'s candidates."""
        f = np.asarray(fitness, dtype=float).reshape(-1)
        if f.shape != (self.population,):
            raise ValueError(f"fitness: expected shape ({self.population},), got {np.shape(fitness)}")
        X, E = self.ask(), self.directions()
        ranked = np.where(np.isnan(f), -np.inf, f)
        j = int(np.argmax(ranked))
        if ranked[j] > self.best_f:
            self.best_f, self.best_x, self.best_generation = float(ranked[j]), X[j].copy(), self.generation
        g = E.T @ self.shaped(f, X) / (self.population * self.sigma)
        if self.update == "adam":
            self.t += 1
            self.m = self.beta1 * self.m + (1 - self.beta1) * g
            self.v = self.beta2 * self.v + (1 - self.beta2) * g * g
            a = self.learning_rate * np.sqrt(1 - self.beta2**self.t) / (1 - self.beta1**self.t)
            self.mean = self.mean + a * self.m / (np.sqrt(self.v) + self.adam_epsilon)
        else:
            self.mean = self.mean + self.learning_rate * g
        if self.learning_rate > self.learning_rate_min:
            self.learning_rate *= self.learning_rate_decay
        if self.sigma > self.sigma_min:
            self.sigma *= self.sigma_decay
        self.eps = self._draw()
        self.generation += 1
        self.evaluations += self.population

    def run_generation(self, evaluate: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """``tell(evaluate(ask()))``; returns the fitness of the generation's candidates (ask order)."""
        f = np.asarray(evaluate(self.ask()), dtype=float)
        self.tell(f)
        return f

    # ------------------------------------------------------------------ checkpoints
    _ARRAYS = ("mean", "m", "v", "eps", "best_x")
    _FLOATS = ("sigma", "learning_rate", "best_f")
    _INTS = ("t", "generation", "evaluations", "best_generation")

    def state_dict(self) -> dict:
        """Mean, Adam moments, the pending directions, schedules, counters, hall of fame, generator state."""
        d = {name: np.array(getattr(self, name), dtype=float) for name in self._ARRAYS}
        d.update({name: float(getattr(self, name)) for name in self._FLOATS})
        d.update({name: int(getattr(self, name)) for name in self._INTS})
        d["rng_state"] = self.rng.bit_generator.state
        return d

    def load_state_dict(self, d: dict) -> None:
        """Restore a :meth:`state_dict` (hyper-parameters come from the constructor)."""
        for name in self._ARRAYS:
            a = np.array(d[name], dtype=float)
            if a.shape != getattr(self, name).shape:
                raise ValueError(f"state_dict: {name} of shape {a.shape}, expected {getattr(self, name).shape}")
            setattr(self, name, a)
        for name in self._FLOATS:
            setattr(self, name, float(d[name]))
        for name in self._INTS:
            setattr(self, name, int(d[name]))
        self.rng.bit_generator.state = d["rng_state"]
