# One task's share of the paper's results: the parts listed in reproduction.parts (conf/reproduction/<task>.yaml), each in its own sub-folder
# (evolve/, paper/, sarsa_full/, sarsa_partial/, generalisation/, table1/). A part whose outputs exist is
# skipped, and evolution resumes from its checkpoint, so rerunning continues where a run stopped.
name: reproduce
parts: ${reproduction.parts}
seeds: 5                     # evolved cells (the evolve part) run once per seed: seed, seed + 1, ...; the report gives median [min, max]
memory: 1000000              # SARSA's hashed feature table
table1:                      # Table 1's SARSA sweep (Section 4) and the exact search's grid
  trials: 10
  episodes: 300
  alpha: [0.1, 0.2, 0.5]
  lambda_: [0.5, 0.9]
  tilings: [12, 20]
  epsilon: [0.0]
  traces: [accumulating]
  grid: 2000
