# @package _global_
# `plasticrl +experiment=families`: the field's baselines in the same engine (issue 22). Every cell is
#   plasticrl task=<task> rule=<rule> optimizer=<optimizer> seed=<seed> policy.output=winner optimizer.population=200
# (agent=evolve), one run folder per cell: outputs/families/<task>/<rule>/<optimizer>/s<seed>/.
# Budget: the paper's CoSyNe run (Section 3.5), 10 trials x 100 generations x population 200 = 200,000 fitness
# evaluations per cell for every optimiser (each evaluates its whole population once per generation), tested
# 30 x 1000. Narrow it on the command line, e.g. a stated fraction:
#   plasticrl +experiment=families evolution.trials=2 evolution.generations=20 optimizer.population=50
# Reading: policy.output=winner for every rule. With every policy weight at 1.0 (Section 2.1) and one coefficient
# set for all synapses, abcd/abcd_mod change every output's row alike under tanh, so the rows never part and
# every action is a tie (docs/semantics.md, "ABCD rules"); the winner-take-all output breaks that symmetry, and
# all four rules get the same reading. Eq. 3 at the project's default reading: add policy.output=tanh.
# The cells' table and figure afterwards: python -m plasticrl.report families outputs/families
policy:
  output: winner
optimizer:
  population: 200
evaluation:
  progress: false
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/families
    subdir: ${task.name}/${hydra:runtime.choices.rule}/${hydra:runtime.choices.optimizer}/s${seed}
  sweeper:
    params:                  # the first axis slowest: a grid cut short holds whole seeds
      seed: 0,1,2
      task: mountain_car,acrobot
      rule: eq3,abcd,abcd_mod,abcd_synapse
      optimizer: cosyne,cmaes,openai_es
