# gymnasium's Pendulum-v1 with 3 torques (-2, 0, 2), from outside the package: the family is the module
# examples/families/pendulum_family.py (found beside this config folder, or on PYTHONPATH).
#   plasticrl --config-dir examples/families/conf task=pendulum
name: pendulum
family: pendulum_family
max_steps: 200             # gymnasium's TimeLimit
reward_scale: 16.2736044   # the largest cost, pi^2 + 0.1 * 8^2 + 0.001 * 2^2: the rules see rewards in [-1, 0]
physics:
  max_speed: 8.0
  max_torque: 2.0
  dt: 0.05
  g: 10.0
  m: 1.0
  l: 1.0
  start_theta: 3.141592653589793   # hanging down, at rest (gymnasium: uniform in [-pi, pi] x [-1, 1])
  start_theta_dot: 0.0
  n_actions: 3             # torque {-2, 0, 2}
observation:               # policy/tile-coder input = (v - center) / half_range over the family's OBS_NAMES
  center: [0.0, 0.0, 0.0]
  half_range: [1.0, 1.0, 8.0]
  partial: [cos_theta, sin_theta]   # the angle, not its velocity
schedule: null
fitness: {trials: 1, episodes: 10, last: 3, mode: sampled, max_branches: 64}
