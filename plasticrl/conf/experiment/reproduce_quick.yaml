# @package _global_
# `make reproduce-quick` = `plasticrl +experiment=reproduce_quick`: every table and figure at a reduced
# budget (reproduction.quick: fewer evolutionary trials, generations and test trials; cart pole capped at
# reproduction.quick.max_steps steps), in minutes on 2 cores. The report states the budget.
defaults:
  - reproduce
  - _self_
budget: quick
evolution:
  trials: ${reproduction.quick.evolution_trials}
  generations: ${reproduction.quick.generations}
evaluation:
  trials: ${reproduction.quick.test_trials}
task:
  max_steps: ${reproduction.quick.max_steps}
agent:
  seeds: 3
  table1:
    trials: 4
    episodes: 200
    alpha: [0.2, 0.5]
    lambda_: [0.9]
    tilings: [12]
    grid: 1000
