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
