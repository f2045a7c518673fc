# What `make reproduce` runs for mountain_car (conf/agent/reproduce.yaml) and the reduced budget of `make reproduce-quick`.
parts: [evolve, paper, sarsa_full, sarsa_partial, sarsa_full_replacing]
quick: {evolution_trials: 2, generations: 30, test_trials: 10, max_steps: 1000}
profile: bias_first   # the per-task profile (docs/semantics.md, "The study"): mountain car's closest reading over seeds 0-2; not the paper's setting
