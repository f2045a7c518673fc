# Mountain car, Section 3.1 (Sutton & Barto dynamics; start x = -pi/6, v = 0; goal x > 0.5).
name: mountain_car
family: mountain_car
max_steps: 1000
reward_scale: 1.0          # rewards are {-1, 0}: already in [-1, 1]
physics:
  force: 0.001
  gravity: 0.0025
  max_speed: 0.07
  min_position: -1.2
  max_position: 0.6
  goal_position: 0.5
  goal_inclusive: 0        # paper: "greater than 0.5" (gymnasium: >=)
  velocity_penalty: 0.0    # 0: no velocity penalty
  velocity_threshold: 0.005
  start_position: -0.5235987755982988   # -pi/6
  start_velocity: 0.0
  n_actions: 3             # throttle {-1, 0, 1}
observation:               # policy/tile-coder input = (s - center) / half_range, i.e. [-1, 1] over the range
  center: [-0.3, 0.0]
  half_range: [0.9, 0.07]
  partial: [position]
schedule: null
fitness: {trials: 1, episodes: 10, last: 3}        # Section 3.5
test: {trials: 30, episodes: 1000, last: 200}      # Sections 3.4-3.5, Table 2
paper_rule: [0.397, -0.768, -0.423, -0.083, 0.391, 0.027]   # Table 4 (pre, post, theta, r, bias, out)
evolution:                 # Section 3.5: the paper's optimiser settings for this task
  optimizer: cosyne
  population: 200
  mutation_prob: 0.3
  mutation_scale: 0.3
sarsa:                     # Appendix A, Table 3 (window_action: the previous action joins the features)
  full: {alpha: 0.2, gamma: 1.0, lambda_: 0.9, epsilon: 0.0, tilings: 12, intervals: 16, window: 0}
  partial: {alpha: 0.2, gamma: 1.0, lambda_: 0.9, epsilon: 0.0, tilings: 20, intervals: 16, window: 1, window_action: true}
reproduce: [evolve, paper, sarsa_full, sarsa_partial, sarsa_full_replacing]        # what `make reproduce` runs for this task (conf/agent/reproduce.yaml)
quick: {evolution_trials: 2, generations: 30, test_trials: 5, max_steps: 1000}   # the reduced budget of `make reproduce-quick`
