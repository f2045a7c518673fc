hydra:
  run:
    dir: outputs/issue34/ns_mountain_car/cosyne11_validated/s2
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${agent.name}/${task.name}/${dirname:${hydra:job.override_dirname}}
  launcher:
    _target_: hydra._internal.core_plugins.basic_launcher.BasicLauncher
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params: null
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
  mode: RUN
  searchpath: []
  callbacks:
    sweep_summary:
      _target_: plasticrl.cli.SweepSummary
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra.run.dir=outputs/issue34/ns_mountain_car/cosyne11_validated/s2
    - hydra.mode=RUN
    task:
    - task=ns_mountain_car
    - optimizer.scheme=cosyne11
    - evolution.select=validated
    - seed=2
    - threads=1
    - evaluation.progress=false
  job:
    name: plasticrl
    chdir: false
    override_dirname: evolution.select=validated,optimizer.scheme=cosyne11,seed=2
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
    cwd: /work/wt-repro
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/wt-repro/plasticrl/conf
      schema: file
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: /work/wt-repro/outputs/issue34/ns_mountain_car/cosyne11_validated/s2
    choices:
      rule: eq3
      agent: evolve
      task: ns_mountain_car
      optimizer: cosyne
      reproduction: ns_mountain_car
      sarsa: ns_mountain_car
      evolution_task@evolution: ns_mountain_car
      evaluation_task@evaluation: ns_mountain_car
      optimizer_task@optimizer: cosyne_ns_mountain_car
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: basic
      hydra/output: default
  verbose: false
