"""The optimisers' settings and their defaults: defined once, here.

The Hydra configs (``conf/optimizer/*.yaml``) are these dataclasses registered as schemas
(:func:`plasticrl.config.register_schemas`), and the optimiser classes take their defaults from them,
so the CLI and the Python API cannot disagree. Defaults are the paper's (Section 3.5): CoSyNe with a
population of 200, mutation probability and Cauchy scale 0.3, permutation probability 1.0; CMA-CoSyNe
with the pole-balancing settings (80, 0.4, 0.4) and 20 (1+1)-CMA-ES iterations from a step size of 1.0.
Per-task values are specialisations (``conf/optimizer_task/<optimizer>_<task>.yaml``).

The field's baselines (issue 22), with the sources of their defaults in ``docs/semantics.md``: full CMA-ES
through pycma (Hansen's ``cma`` package; population ``null`` is pycma's ``4 + floor(3 ln n)``, ``sigma0 = 0.5``
a quarter of the initial range's width, started at its centre) and OpenAI-ES (Salimans et al. 2017, with the
published settings of Najarro & Risi 2020's HebbianMetaLearning: population 200, sigma 0.1 decaying by 0.999
to 0.01, a fitness penalty of 0.01 mean(w^2), mean started N(0, 1); Adam with step size 0.05, Salimans et al.'s step/noise ratio 0.01/0.02 at sigma 0.1).

:func:`initial_point` and the ``check_*`` helpers are shared by those optimisers.
"""

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Dict, List, Optional

import numpy as np

from plasticrl.errors import require


@dataclass
class CoSyNeSettings:
    name: str = "cosyne"
    population: int = 200
    n_offspring: Optional[int] = None  # null: population // 4
    mutation_prob: float = 0.3
    mutation_scale: float = 0.3  # Cauchy noise scale
    permutation_prob: float = 1.0  # Section 3.5
    permute_offspring: bool = True  # JMLR p. 956 "permuted all members"
    elitism: bool = True  # best row kept out of the permutation (docs/semantics.md)
    init_range: List[float] = field(default_factory=lambda: [-1.0, 1.0])
    scheme: str = "jmlr"  # jmlr (JMLR 2008 Algorithm 2, as before) | cosyne11 (Gomez's released CoSyNE 1.1, CoSyNE.cpp)
    stagnation: Optional[int] = 20  # cosyne11's burst-mutation window in generations (the release's main: 20); null: off


@dataclass
class CMACoSyNeSettings(CoSyNeSettings):
    name: str = "cma_cosyne"
    population: int = 80
    mutation_prob: float = 0.4
    mutation_scale: float = 0.4
    cma_iterations: int = 20
    cma_sigma: float = 1.0
    cma_variant: str = "2009"
    lamarckian: bool = True


@dataclass
class CMAESSettings:
    name: str = "cmaes"
    population: Optional[int] = None  # pycma's popsize; null: pycma's default 4 + floor(3 ln n)
    sigma0: float = 0.5  # a quarter of init_range's width (pycma's advice for sigma0)
    x0: str = "center"  # the initial mean: center | uniform | normal (initial_point)
    init_range: List[float] = field(default_factory=lambda: [-1.0, 1.0])
    options: Dict[str, Any] = field(default_factory=dict)  # further pycma options (cma.CMAOptions)


@dataclass
class OpenAIESSettings:
    name: str = "openai_es"
    population: int = 200  # even: antithetic pairs (HebbianMetaLearning --popsize 200)
    sigma: float = 0.1  # HebbianMetaLearning --sigma 0.1
    sigma_decay: float = 0.999  # sigma *= 0.999 while sigma > sigma_min (HebbianMetaLearning)
    sigma_min: float = 0.01
    update: str = "adam"  # adam (Salimans et al. 2017) | sgd (HebbianMetaLearning's plain step)
    learning_rate: float = 0.05  # Adam step: 0.5 sigma, es-starter's 0.01 / 0.02; HebbianMetaLearning's sgd: 0.2
    learning_rate_decay: float = 1.0  # HebbianMetaLearning: 0.995 while learning_rate > learning_rate_min
    learning_rate_min: float = 0.001
    adam_beta1: float = 0.9
    adam_beta2: float = 0.999
    adam_epsilon: float = 1e-8
    weight_decay: float = 0.01  # fitness penalty weight_decay * mean(w^2) before ranking (HebbianMetaLearning)
    x0: str = "normal"  # the initial mean: N(0, 1) as HebbianMetaLearning's default --distribution normal
    init_range: List[float] = field(default_factory=lambda: [-1.0, 1.0])  # for x0 = center | uniform


SETTINGS = {"cosyne": CoSyNeSettings, "cma_cosyne": CMACoSyNeSettings, "cmaes": CMAESSettings,
            "openai_es": OpenAIESSettings}


def defaults(cls, exclude=("name",)) -> dict:
    """The default keyword arguments of a settings class (without ``name``)."""
    return {k: v for k, v in asdict(cls()).items() if k not in exclude}


def merged(cls, settings: dict, key_prefix: str, label: str) -> dict:
    """``cls``'s defaults updated with ``settings``; an unknown key is a ConfigError naming it."""
    values = defaults(cls)
    unknown = sorted(set(settings) - set(values))
    require(not unknown, f"{key_prefix}.{unknown[0] if unknown else ''}", f"unknown {label} setting; allowed: {sorted(values)}")
    values.update(settings)
    return values


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.number)) and not isinstance(v, (bool, np.bool_)) and math.isfinite(v)


def check_number(v, key: str, low: float = 0.0, high: float = math.inf, closed: str = "") -> float:
    """``v`` as a float in ``(low, high)``; ``closed`` may hold ``"low"`` / ``"high"`` to include an end."""
    ok = _is_number(v) and (v >= low if "low" in closed else v > low) and (v <= high if "high" in closed else v < high)
    lo, hi = ("[" if "low" in closed else "(") + f"{low:g}", f"{high:g}" + ("]" if "high" in closed else ")")
    require(ok, key, f"must be a finite number in {lo}, {hi}, got {v!r}")
    return float(v)


def check_int(v, key: str, low: int, even: bool = False) -> int:
    """``v`` as an integer ``>= low`` (and even if asked)."""
    ok = isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_)) and v >= low and not (even and v % 2)
    require(ok, key, f"must be an {'even ' if even else ''}integer >= {low}, got {v!r}")
    return int(v)


def check_choice(v, key: str, choices) -> str:
    require(v in choices, key, f"must be one of {list(choices)}, got {v!r}")
    return v


def check_range(r, key: str) -> tuple[float, float]:
    ok = (isinstance(r, (list, tuple)) and len(r) == 2 and all(_is_number(v) for v in r) and r[0] < r[1])
    require(ok, key, f"must be [low, high] with finite low < high, got {r!r}")
    return float(r[0]), float(r[1])


X0_CHOICES = ("center", "uniform", "normal")


def initial_point(kind: str, init_range: tuple[float, float], n: int, rng: np.random.Generator) -> np.ndarray:
    """The starting mean of a distribution-based optimiser: the centre of ``init_range`` (no draw), one draw
    from ``U(init_range)``, or one from ``N(0, I)``."""
    lo, hi = init_range
    if kind == "center":
        return np.full(n, 0.5 * (lo + hi))
    if kind == "uniform":
        return rng.uniform(lo, hi, size=n)
    return rng.standard_normal(n)
