"""Optimisers for the learning-rule weights. **Fitness is maximised throughout.**

* :class:`CoSyNe` -- Cooperative Synapse NeuroEvolution (Gomez, Schmidhuber & Miikkulainen 2008, JMLR 9).
* :class:`OnePlusOneCMA` -- a batch of (1+1)-CMA-ES instances with the Cholesky update (Igel, Suttorp & Hansen
  2006; Suttorp, Hansen & Igel 2009).
* :class:`CMACoSyNe` -- the paper's memetic CMA-CoSyNe: CoSyNe with a (1+1)-CMA-ES local search as fitness.
* :class:`CMAES` -- full CMA-ES (Hansen & Ostermeier 2001) through pycma, checkpointed by replay (issue 22's
  field baseline).
* :class:`OpenAIES` -- OpenAI-ES (Salimans et al. 2017) with Najarro & Risi's (2020) settings (field baseline).

Each has ``ask()`` / ``tell(fitness)`` over plain numpy arrays and ``state_dict()`` / ``load_state_dict()`` for
checkpoints; hyper-parameters are validated at construction (bad values raise
:class:`plasticrl.errors.ConfigError` naming the key, e.g. ``optimizer.population``).

What the evolution loop reads of one (``plasticrl.jobs.evolve.PROTOCOL``): ``run_generation(evaluate)``,
``generation``, ``best_f``, ``best_x``, ``state_dict()``, ``load_state_dict(d)``. A class with those, named
``Optimizer`` in a user's module, runs through ``optimizer.module`` (examples/optimizers/, docs/extending.md).
"""

from plasticrl.optim.cmaes import VARIANTS, CMAParams, MinimiseResult, OnePlusOneCMA, minimise, rank_one_update, spawn_generators
from plasticrl.optim.cosyne import CoSyNe, CoSyNeParams, cauchy_mutation, one_point_crossover, permute_subpopulations
from plasticrl.optim.memetic import CMACoSyNe, LocalSearchResult, cma_local_search
from plasticrl.optim.openai_es import OpenAIES, centred_ranks
from plasticrl.optim.pycma_es import CMAES

__all__ = [
    "VARIANTS",
    "CMAParams",
    "MinimiseResult",
    "OnePlusOneCMA",
    "minimise",
    "rank_one_update",
    "spawn_generators",
    "CoSyNe",
    "CoSyNeParams",
    "cauchy_mutation",
    "one_point_crossover",
    "permute_subpopulations",
    "CMACoSyNe",
    "LocalSearchResult",
    "cma_local_search",
    "CMAES",
    "OpenAIES",
    "centred_ranks",
]
