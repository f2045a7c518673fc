"""The optimisers' settings and their defaults: defined once, here.

The Hydra configs (``conf/optimizer/*.yaml``) are these dataclasses registered as schemas
(:func:`plasticrl.config.register_schemas`), and the optimiser classes take their defaults from them,
so the CLI and the Python API cannot disagree. Defaults are the paper's (Section 3.5): CoSyNe with a
population of 200, mutation probability and Cauchy scale 0.3, permutation probability 1.0; CMA-CoSyNe
with the pole-balancing settings (80, 0.4, 0.4) and 20 (1+1)-CMA-ES iterations from a step size of 1.0.
Per-task values are specialisations (``conf/optimizer_task/<optimizer>_<task>.yaml``).
"""

from dataclasses import asdict, dataclass, field
from typing import List, Optional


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


SETTINGS = {"cosyne": CoSyNeSettings, "cma_cosyne": CMACoSyNeSettings}


def defaults(cls, exclude=("name",)) -> dict:
    """The default keyword arguments of a settings class (without ``name``)."""
    return {k: v for k, v in asdict(cls()).items() if k not in exclude}
