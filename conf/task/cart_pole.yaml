# Cart pole, as set up by Gomez et al. 2008 (single pole): RK4 at 0.01 s, a decision every 0.02 s,
# +-2.4 m track, fail past 12 degrees, start at 4 degrees, +1 a step, success at 100,000 steps.
name: cart_pole
family: cart_pole
max_steps: 100000
reward_scale: 1.0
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
fitness: {trials: 5, episodes: 10, last: 3}
test: {trials: 30, episodes: 1000, last: 200}
paper_rule: [19.139, -14.770, -29.677, 12.448, -38.158, -2.903]
evolution:                 # Section 3.5: the paper's optimiser settings for this task
  optimizer: cma_cosyne
  population: 80
  mutation_prob: 0.4
  mutation_scale: 0.4
sarsa:                     # Appendix A, Table 3 (window_action: the previous action joins the features)
  full: {alpha: 0.9, gamma: 1.0, lambda_: 0.7, epsilon: 0.01, tilings: 10, intervals: 16, window: 0, q_init: 10000.0}   # q_init: not in Table 3, see docs/semantics.md
  partial: {alpha: 0.3, gamma: 1.0, lambda_: 0.9, epsilon: 0.1, tilings: 12, intervals: 16, window: 1, window_action: true}
reproduce: [evolve, paper, sarsa_full, sarsa_partial]        # what `make reproduce` runs for this task (conf/agent/reproduce.yaml)
quick: {evolution_trials: 2, generations: 5, test_trials: 5, max_steps: 1000}   # the reduced budget of `make reproduce-quick`
