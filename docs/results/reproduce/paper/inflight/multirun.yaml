hydra:
  run:
    dir: outputs/${agent.name}/${task.name}/${dirname:${hydra:job.override_dirname}}
  sweep:
    dir: outputs/reproduce/${budget}
    subdir: ${task.name}
  launcher:
    _target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
    n_jobs: 2
    backend: null
    prefer: processes
    require: null
    verbose: 0
    timeout: null
    pre_dispatch: 2*n_jobs
    batch_size: auto
    temp_folder: null
    max_nbytes: null
    mmap_mode: r
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params:
      task: mountain_car,acrobot,cart_pole,ns_mountain_car,mountain_car_vp
  help:
    app_name: plasticrl
    header: "plasticrl: evolved nonlinear local RL rules (the paper's protocol), SARSA(lambda)\
      \ baseline, reproduction.\n\nExamples:\n  plasticrl agent=rule agent.weights=paper\
      \ task=acrobot     test a Table 4 rule (30 trials x 1000 episodes)\n  plasticrl\
      \ task=acrobot optimizer=cosyne rule=eq2 seed=3   evolve, then test the gen-0\
      \ and best rules\n  plasticrl agent=sarsa task=cart_pole observability=full\
      \   the SARSA(lambda) baseline\n  plasticrl +experiment=reproduce_quick    \
      \                 every table and figure, reduced budget\n  plasticrl -m task=mountain_car,acrobot\
      \ seed=0,1           a sweep (hydra/launcher=local: parallel)\n  plasticrl +reading=onehot3\
      \ task=cart_pole                 a named reading (conf/reading: output_major,\
      \ bias_first, input_major = the default, onehot3; departures: expected, horizon,\
      \ sync, sync_horizon, sync_expected, input_expected)\n  plasticrl +experiment=study\
      \                               readings x tasks x seeds at the paper's scale,\
      \ resumable (make study)\n  plasticrl +experiment=transfer transfer.missing=table4\
      \    rules tested on every task; +experiment=general: one rule for all\nOutputs:\
      \ outputs/<agent>/<task>/<overrides>/ (online.parquet, evolution.parquet, rule_*.json).\n\
      Fitness is maximised. Readings the paper leaves open: policy.* and rule.* (docs/semantics.md).\n\
      task.fitness.mode=sampled|expected (Section 3.5's trials, or the exact expectation\
      \ over tie-break branches);\nevaluation.memo (copy repeated branches) and evaluation.kernel=lanes|scalar\
      \ give identical numbers;\nevaluation.math=portable gives the same numbers on\
      \ every machine (libm's depend on the CPU).\n"
    footer: 'Print the composed config without running: plasticrl --cfg job [overrides].
      Hydra''s own options: --hydra-help.

      '
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
  env: {}
  mode: MULTIRUN
  searchpath: []
  callbacks:
    sweep_summary:
      _target_: plasticrl.cli.SweepSummary
    report:
      _target_: plasticrl.report.callback.ReportCallback
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra/launcher=local
    task:
    - +experiment=reproduce
    - agent.seeds=3
    - threads=1
    - task=cart_pole,ns_mountain_car,mountain_car,acrobot,mountain_car_vp
  job:
    name: plasticrl
    chdir: false
    override_dirname: +experiment=reproduce,agent.seeds=3
    id: ???
    num: ???
    config_name: config
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys:
        - agent
        - task
        - threads
        - evaluation.progress
        - evaluation.backend
        - evaluation.memo
        - ray.address
        - ray.chunks
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/r
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/r/plasticrl/conf
      schema: file
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: ???
    choices:
      experiment: reproduce
      rule: eq3
      agent: reproduce
      task: mountain_car
      optimizer: cosyne
      reproduction: mountain_car
      sarsa: mountain_car
      evaluation_task@evaluation: mountain_car
      optimizer_task@optimizer: cosyne_mountain_car
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: local
      hydra/output: default
  verbose: false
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
  name: cosyne
  population: 200
  n_offspring: null
  mutation_prob: 0.3
  mutation_scale: 0.3
  permutation_prob: 1.0
  permute_offspring: true
  elitism: true
  init_range:
  - -1.0
  - 1.0
task:
  name: mountain_car
  family: mountain_car
  max_steps: 1000
  reward_scale: 1.0
  physics:
    force: 0.001
    gravity: 0.0025
    max_speed: 0.07
    min_position: -1.2
    max_position: 0.6
    goal_position: 0.5
    goal_inclusive: 0
    velocity_penalty: 0.0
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
  schedule: null
  fitness:
    trials: 1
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
    alpha: 0.2
    gamma: 1.0
    lambda_: 0.9
    epsilon: 0.0
    tilings: 12
    intervals: 16
    window: 0
    traces: accumulating
    index: hashed
  partial:
    alpha: 0.2
    gamma: 1.0
    lambda_: 0.9
    epsilon: 0.0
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
  quick:
    evolution_trials: 2
    generations: 30
    test_trials: 10
    max_steps: 1000
  profile: bias_first
budget: paper
