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
  hidden: []
  recurrent: true
  init: ones
  init_scale: 0.1
evaluation:
  trials: 30
  episodes: 3000
  last: 500
  backend: local
  memo: true
  kernel: lanes
  math: libm
  progress: false
evolution:
  trials: 10
  generations: 100
  target: ${oc.select:task.max_return,null}
  select: validated
  validation:
    candidates: 10
    trials: 3
    episodes: ${evaluation.episodes}
    last: ${evaluation.last}
    mode: sampled
ray:
  address: null
  chunks: null
optimizer:
  name: cosyne
  population: 100
  n_offspring: null
  mutation_prob: 0.3
  mutation_scale: 0.3
  permutation_prob: 1.0
  permute_offspring: true
  elitism: true
  init_range:
  - -1.0
  - 1.0
  scheme: cosyne11
  stagnation: 20
task:
  name: ns_mountain_car
  family: mountain_car
  max_steps: 1000
  reward_scale: 100.0
  physics:
    force: 0.001
    gravity: 0.0025
    max_speed: 0.07
    min_position: -1.2
    max_position: 0.6
    goal_position: 0.5
    goal_inclusive: 0
    velocity_penalty: -100.0
    velocity_threshold: 0.005
    start_position: -0.5235987755982988
    start_velocity: 0.0
    n_actions: 3
  observation:
    center:
    - -0.3
    - 0.0
    half_range:
    - 0.9
    - 0.07
    partial:
    - position
  schedule:
    parameter: gravity
    scale: 0.005
    levels:
    - 0.0
    - 0.5
    - 0.0
    - 1.0
    - 0.5
    - 1.0
    block: 50
  fitness:
    trials: 5
    episodes: 350
    last: 350
    mode: sampled
    max_branches: 64
agent:
  name: evolve
  checkpoint: true
rule:
  name: eq3
  form: 3
  window: 1
  state_reset: step
  recurrent_pre: input
  update: async
  share: all
sarsa:
  full:
    alpha: 0.1
    gamma: 1.0
    lambda_: 0.95
    epsilon: 0.05
    tilings: 20
    intervals: 16
    window: 0
    traces: accumulating
    index: hashed
  partial:
    alpha: 0.15
    gamma: 1.0
    lambda_: 0.95
    epsilon: 0.05
    tilings: 20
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
  - sarsa_full_replacing
  - generalisation
  quick:
    evolution_trials: 2
    generations: 10
    test_trials: 10
    max_steps: 1000
  generalisation:
    levels:
    - 0.0
    - 0.25
    - 0.0
    - 0.5
    - 0.0
    - 0.75
    - 0.0
    - 1.0
    - 0.25
    - 0.5
    - 0.25
    - 0.75
    - 0.25
    - 1.0
    - 0.5
    - 0.75
    - 0.5
    - 1.0
    - 0.75
    - 1.0
    - 0.0
    block: 10
    episodes: 210
  profile: null
