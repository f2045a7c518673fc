# What `make reproduce` runs for cart_pole (conf/agent/reproduce.yaml) and the reduced budget of `make reproduce-quick`.
parts: [evolve, paper, sarsa_full, sarsa_partial]
quick: {evolution_trials: 2, generations: 20, test_trials: 10, max_steps: 1000}
profile: onehot3   # the per-task profile: cart pole's closest reading at the study's reduced budget (3 x 100, cap 2000; docs/semantics.md); not the paper's setting
