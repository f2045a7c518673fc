# What `make reproduce` runs for ns_mountain_car (conf/agent/reproduce.yaml) and the reduced budget of `make reproduce-quick`.
parts: [evolve, paper, sarsa_full, sarsa_partial, sarsa_full_replacing, generalisation]
quick: {evolution_trials: 2, generations: 10, test_trials: 10, max_steps: 1000}
generalisation:            # Figure 2B: 10-episode blocks over five levels, all 20 ordered pairs in 210 episodes
  levels: [0.0, 0.25, 0.0, 0.5, 0.0, 0.75, 0.0, 1.0, 0.25, 0.5, 0.25, 0.75, 0.25, 1.0, 0.5, 0.75, 0.5, 1.0, 0.75, 1.0, 0.0]
  block: 10
  episodes: 210
profile: null   # the uniform default (input-major order) is NS mountain car's closest reading at the paper's scale, seeds 0-2 (-219.6 against -219.8; output_major -242.5; docs/semantics.md); at the study's reduced budget (1 x 20) it was output_major
