# Acrobot, Sutton & Barto 1998 section 11.3; start at rest hanging down, 1000-step cap.
name: acrobot
family: acrobot
max_steps: 1000
reward_scale: 1.0
physics:
  m1: 1.0
  m2: 1.0
  l1: 1.0
  lc1: 0.5
  lc2: 0.5
  i1: 1.0
  i2: 1.0
  g: 9.8
  max_vel1: 12.566370614359172    # 4 pi
  max_vel2: 28.274333882308138    # 9 pi
  torque: 1.0
  dt: 0.2
  integrator: 0            # 0: one RK4 step of 0.2 s (gymnasium Acrobot-v1); 1: explicit Euler substeps (the book: 4 x 0.05 s); 2: RL-Library's semi-implicit Euler substeps
  substeps: 4
  n_actions: 3             # torque {-1, 0, 1}
  coriolis_sign: -1.0      # -1: the book's equations; +1: RL-Library's sign of the 2 m2 l1 lc2 w1 w2 sin(t2) term
  angle_limits: 0          # 0: angles wrapped to [-pi, pi]; 1: RL-Library's hard stop at +-pi (velocity set to 0)
observation:
  center: [0.0, 0.0, 0.0, 0.0]
  half_range: [3.141592653589793, 3.141592653589793, 12.566370614359172, 28.274333882308138]
  partial: [theta1, theta2]
schedule: null
fitness: {trials: 1, episodes: 10, last: 3}
test: {trials: 30, episodes: 1000, last: 200}
paper_rule: [-0.036, 0.115, -0.113, -0.118, 2.077, 0.066]
evolution:                 # Section 3.5: the paper's optimiser settings for this task
  optimizer: cosyne
  population: 200
  mutation_prob: 0.3
  mutation_scale: 0.3
sarsa:                     # Appendix A, Table 3 (window_action: the previous action joins the features)
  full: {alpha: 0.2, gamma: 1.0, lambda_: 0.9, epsilon: 0.0, tilings: 12, intervals: 16, window: 0}
  partial: {alpha: 0.2, gamma: 1.0, lambda_: 0.9, epsilon: 0.0, tilings: 12, intervals: 16, window: 1, window_action: false}
reproduce: [evolve, paper, sarsa_full, sarsa_partial, sarsa_full_replacing]        # what `make reproduce` runs for this task (conf/agent/reproduce.yaml)
quick: {evolution_trials: 2, generations: 30, test_trials: 5, max_steps: 1000}   # the reduced budget of `make reproduce-quick`
