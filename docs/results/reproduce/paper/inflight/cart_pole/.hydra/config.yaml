seed: 0
observability: partial
threads: 1
policy:
  init_weight: 1.0
  argmax: net
  order: input
  bias_position: last
  reset_state: true
  output: tanh
evaluation:
  trials: 30
  episodes: 1000
  last: 200
  backend: local
  memo: true
  kernel: lanes
  math: libm
  progress: false
evolution:
  trials: 10
  generations: 100
  target: ${oc.select:task.max_return,null}
ray:
  address: null
  chunks: null
optimizer:
  name: cma_cosyne
  population: 80
  n_offspring: null
  mutation_prob: 0.4
  mutation_scale: 0.4
  permutation_prob: 1.0
  permute_offspring: true
  elitism: true
  init_range:
  - -1.0
  - 1.0
  cma_iterations: 20
  cma_sigma: 1.0
  cma_variant: '2009'
  lamarckian: true
task:
  name: cart_pole
  family: cart_pole
  max_steps: 100000
  reward_scale: 1.0
  max_return: ${.max_steps}
  physics:
    gravity: 9.8
    mass_cart: 1.0
    mass_pole: 0.1
    half_length: 0.5
    force_mag: 10.0
    dt: 0.02
    integrator: 0
    substeps: 2
    x_threshold: 2.4
    theta_threshold: 0.20943951023931953
    start_theta: 0.06981317007977318
    n_actions: 2
    fail_reward: 1.0
  observation:
    center:
    - 0.0
    - 0.0
    - 0.0
    - 0.0
    half_range:
    - 2.4
    - 2.0
    - 0.20943951023931953
    - 3.0
    partial:
    - x
    - theta
  schedule: null
  fitness:
    trials: 5
    episodes: 10
    last: 3
    mode: sampled
    max_branches: 64
agent:
  name: reproduce
  parts: ${reproduction.parts}
  seeds: 3
  memory: 1000000
  table1:
    trials: 10
    episodes: 300
    alpha:
    - 0.1
    - 0.2
    - 0.5
    lambda_:
    - 0.5
    - 0.9
    tilings:
    - 12
    - 20
    epsilon:
    - 0.0
    traces:
    - accumulating
    grid: 2000
rule:
  name: eq3
  form: 3
  window: 1
  state_reset: step
  recurrent_pre: input
  update: async
sarsa:
  full:
    alpha: 0.9
    gamma: 1.0
    lambda_: 0.7
    epsilon: 0.01
    tilings: 10
    intervals: 16
    window: 0
    q_init: 10000.0
    traces: accumulating
    index: hashed
  partial:
    alpha: 0.3
    gamma: 1.0
    lambda_: 0.9
    epsilon: 0.1
    tilings: 12
    intervals: 16
    window: 1
    window_action: true
    traces: accumulating
    index: hashed
reproduction:
  parts:
  - evolve
  - paper
  - sarsa_full
  - sarsa_partial
  quick:
    evolution_trials: 2
    generations: 20
    test_trials: 10
    max_steps: 1000
  profile: onehot3
budget: paper
