"""An optimiser from outside the package: a (1 + lambda) hill climber on the learning rule's weights.

``conf/optimizer/hill_climber.yaml`` beside this file names it (``module: hill_climber``); with
``plasticrl --config-dir examples/optimizers/conf optimizer=hill_climber`` the module is found beside that config
folder (or on ``PYTHONPATH``), and every other key of the YAML is a keyword argument of :class:`Optimizer`.

The contract (``plasticrl/optim/__init__.py``): ``Optimizer(n_weights, rng, **settings)`` and

* ``run_generation(evaluate) -> fitness``: ``evaluate`` takes the candidates ``[P, n_weights]`` and returns their
  fitness ``[P]`` (maximised); the optimiser calls it once a generation;
* ``generation`` (generations run), ``evaluations`` (candidates evaluated), ``best_f`` / ``best_x`` (the best
  single evaluation so far and its weights);
* ``state_dict()`` (numbers, strings, lists, numeric arrays: what a checkpoint holds) and ``load_state_dict(d)``.

Each generation evaluates the parent again beside ``population - 1`` children ``parent + sigma * N(0, 1)``; the
best of the generation is the next parent (re-evaluating the parent keeps a lucky sample from ruling for ever).
"""

import numpy as np

from plasticrl.errors import ConfigError


class Optimizer:
    def __init__(self, n_weights: int, rng: np.random.Generator, population: int = 16, sigma: float = 0.1,
                 init_range=(-1.0, 1.0)):
        if isinstance(population, bool) or not isinstance(population, int) or population < 2:
            raise ConfigError("optimizer.population", f"must be an integer >= 2, got {population!r}")
        if not isinstance(sigma, (int, float)) or not sigma > 0:
            raise ConfigError("optimizer.sigma", f"must be a number > 0, got {sigma!r}")
        lo, hi = (float(v) for v in init_range)
        self.population, self.sigma, self.rng = population, float(sigma), rng
        self.parent = rng.uniform(lo, hi, n_weights)
        self.generation = self.evaluations = 0
        self.best_f, self.best_x = -np.inf, self.parent.copy()

    def ask(self) -> np.ndarray:
        noise = self.rng.standard_normal((self.population - 1, self.parent.size))
        return np.vstack([self.parent, self.parent + self.sigma * noise])

    def tell(self, candidates: np.ndarray, fitness: np.ndarray) -> None:
        i = int(np.argmax(fitness))
        self.parent = candidates[i].copy()
        if fitness[i] > self.best_f:
            self.best_f, self.best_x = float(fitness[i]), candidates[i].copy()
        self.generation += 1
        self.evaluations += len(fitness)

    def run_generation(self, evaluate) -> np.ndarray:
        candidates = self.ask()
        fitness = np.asarray(evaluate(candidates), dtype=float)
        self.tell(candidates, fitness)
        return fitness

    def state_dict(self) -> dict:
        return dict(parent=self.parent.copy(), best_x=self.best_x.copy(), best_f=float(self.best_f),
                    generation=self.generation, evaluations=self.evaluations, rng=self.rng.bit_generator.state)

    def load_state_dict(self, d: dict) -> None:
        self.parent, self.best_x = np.array(d["parent"], dtype=float), np.array(d["best_x"], dtype=float)
        self.best_f, self.generation, self.evaluations = float(d["best_f"]), int(d["generation"]), int(d["evaluations"])
        self.rng.bit_generator.state = d["rng"]
