# Cart pole, as set up by Gomez et al. 2008 (single pole): RK4 at 0.01 s, a decision every 0.02 s,
# +-2.4 m track, fail past 12 degrees, start at 4 degrees, +1 a step, success at 100,000 steps.
defaults:                  # Section 3.3: the paper evolves cart pole's rule with CMA-CoSyNe (optimizer=cosyne to compare)
  - override /optimizer@_global_.optimizer: cma_cosyne
name: cart_pole
family: cart_pole
max_steps: 100000
reward_scale: 1.0
max_return: ${.max_steps}  # the best possible return (+1 a step up to the cap): evolution.target's default
physics:
  gravity: 9.8
  mass_cart: 1.0
  mass_pole: 0.1
  half_length: 0.5
  force_mag: 10.0
  dt: 0.02
  integrator: 0            # 0: RK4 substeps; 1: Euler substeps (substeps=1: gymnasium CartPole-v1 "euler")
  substeps: 2
  x_threshold: 2.4
  theta_threshold: 0.20943951023931953   # 12 degrees
  start_theta: 0.06981317007977318       # 4 degrees
  n_actions: 2             # +-10 N
  fail_reward: 1.0         # reward of the failing step (gymnasium: +1, like every step); 0 or -1 gives the rule a failure signal
observation:
  center: [0.0, 0.0, 0.0, 0.0]
  half_range: [2.4, 2.0, 0.20943951023931953, 3.0]
  partial: [x, theta]
schedule: null
fitness: {trials: 5, episodes: 10, last: 3, mode: sampled, max_branches: 64}
