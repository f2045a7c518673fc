# Full CMA-ES (Hansen & Ostermeier 2001) through pycma (pip install cma). Fitness is maximised (pycma is told -fitness).
# Keys and defaults in plasticrl.optim.settings.CMAESSettings: population (null: pycma's 4 + 3 ln n), sigma0 0.5,
# x0 center of init_range [-1, 1], options: further pycma options. Checkpoints replay the stored fitness from the seed.
defaults:
  - cmaes_schema
  - _self_
name: cmaes
