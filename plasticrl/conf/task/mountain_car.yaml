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
# fitness.mode: sampled (Section 3.5: `trials` independent RL trials) | expected (the exact expectation over the
# tie-break branches, enumerated up to `max_branches` leaves; past the cap the rest of the probability mass is
# estimated from `trials` sampled trials; a departure from Section 3.5, see docs/semantics.md)
fitness: {trials: 1, episodes: 10, last: 3, mode: sampled, max_branches: 64}        # Section 3.5; mode, max_branches: see above
