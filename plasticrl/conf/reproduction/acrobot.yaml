# What `make reproduce` runs for acrobot (conf/agent/reproduce.yaml) and the reduced budget of `make reproduce-quick`.
parts: [evolve, paper, sarsa_full, sarsa_partial, sarsa_full_replacing]
quick: {evolution_trials: 2, generations: 30, test_trials: 10, max_steps: 1000}
profile: null   # the uniform default (input-major order) is acrobot's closest reading (docs/semantics.md, "The study")
