# Non-stationary mountain car (White 2006; Section 3.1): the VP task with gravity = 0.005 * p,
# p following {0, 0.5, 0, 1, 0.5, 1} in 50-episode blocks, repeating every 300 episodes.
defaults:
  - mountain_car
  - _self_
name: ns_mountain_car
reward_scale: 100.0
physics:
  velocity_penalty: -100.0
schedule:
  parameter: gravity
  scale: 0.005             # g = 0.005 * p: p = 0.5 is the standard 0.0025 (see docs/semantics.md)
  levels: [0.0, 0.5, 0.0, 1.0, 0.5, 1.0]
  block: 50
fitness: {trials: 5, episodes: 350, last: 350}     # Section 3.5: mean over all episodes and trials
test: {trials: 30, episodes: 3000, last: 500}
paper_rule: [0.043, 0.338, -0.451, 0.633, 0.921, -0.191]
evolution:                 # Section 3.5: the paper's optimiser settings for this task
  optimizer: cosyne
  population: 100
  mutation_prob: 0.3
  mutation_scale: 0.3
sarsa:                     # Appendix A, Table 3 (window_action: the previous action joins the features)
  full: {alpha: 0.1, gamma: 1.0, lambda_: 0.95, epsilon: 0.05, tilings: 20, intervals: 16, window: 0}
  partial: {alpha: 0.15, gamma: 1.0, lambda_: 0.95, epsilon: 0.05, tilings: 20, intervals: 16, window: 1, window_action: true}
reproduce: [evolve, paper, sarsa_full, sarsa_partial, sarsa_full_replacing, generalisation]        # what `make reproduce` runs for this task (conf/agent/reproduce.yaml)
quick: {evolution_trials: 2, generations: 10, test_trials: 5, max_steps: 1000}   # the reduced budget of `make reproduce-quick`
generalisation:            # Figure 2B: 10-episode blocks over five levels, all 20 ordered pairs in 210 episodes
  levels: [0.0, 0.25, 0.0, 0.5, 0.0, 0.75, 0.0, 1.0, 0.25, 0.5, 0.25, 0.75, 0.25, 1.0, 0.5, 0.75, 0.5, 1.0, 0.75, 1.0, 0.0]
  block: 10
  episodes: 210
