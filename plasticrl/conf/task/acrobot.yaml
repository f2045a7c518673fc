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
fitness: {trials: 1, episodes: 10, last: 3, mode: sampled, max_branches: 64}
