# What `make reproduce` runs for cart_pole (conf/agent/reproduce.yaml) and the reduced budget of `make reproduce-quick`.
parts: [evolve, paper, sarsa_full, sarsa_partial]
quick: {evolution_trials: 2, generations: 20, test_trials: 10, max_steps: 1000}
profile: null   # a reading (conf/reading/) for the per-task profile column: the closest to the paper on this task (docs/semantics.md, "The study"); not the paper's setting
