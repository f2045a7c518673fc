# plasticrl: the top-level config. Every value the paper states is a default here or in a group.
# Each group owns its keys; what belongs to a task *and* another group lives in a specialising group
# chosen by the task's name (Hydra's "specializing configuration"): optimizer_task, evaluation_task,
# sarsa, reproduction. Groups come after _self_, so they override the values below.
defaults:
  - _self_
  - optimizer: cosyne        # CoSyNe; conf/task/cart_pole.yaml picks CMA-CoSyNe (Section 3.3)
  - task: mountain_car
  - agent: evolve
  - rule: eq3
  - optional optimizer_task@optimizer: ${optimizer}_${task}   # Section 3.5's per-task population and mutation
  - optional evaluation_task@evaluation: ${task}              # Section 3.4's per-task testing length
  - optional evolution_task@evolution: ${task}                # the per-task validation horizon (cart pole's cap)
  - optional sarsa: ${task}                                   # Appendix A, Table 3
  - optional reproduction: ${task}                            # what make reproduce runs for the task

seed: 0
observability: partial       # partial (velocities removed) | full
threads: null                # numba threads; null = all cores

policy:                      # Section 2.1, and the readings the paper leaves open (docs/semantics.md)
  init_weight: 1.0
  argmax: net                # net (argmax over the net input) | activation (over tanh)
  order: input               # synapse order the rule visits: input | output (major). input: chosen by the study's criterion (docs/semantics.md, "The study"); the paper gives no order
  bias_position: last        # bias synapse last | first within that order
  reset_state: true          # policy's recurrent activations reset to 0 at each episode start
  output: tanh               # output layer after the argmax: tanh (all keep tanh) | winner (winner's tanh, 0 elsewhere) | onehot
  hidden: []                 # hidden layer sizes, e.g. [128,64]: every synapse of every layer plastic ([]: the paper's one layer; task=gym only)
  recurrent: true            # the output layer reads its own previous outputs (the paper's full recurrence); false: feed-forward
  init: ones                 # starting weights: ones (every weight init_weight, the paper) | normal (N(0, init_scale^2)) | uniform (U(-init_scale, init_scale)); task=gym only
  init_scale: 0.1

evaluation:                  # the testing phase (Section 3.4; conf/evaluation_task/ for the NS task's 3000 / 500)
  trials: 30
  episodes: 1000
  last: 200                  # Table 2 averages the last 200 episodes
  backend: local             # local (numba prange) | ray
  memo: true                 # copy trials whose tie-break choices repeat a simulated branch (same numbers, less work)
  kernel: lanes              # lanes (trials in SIMD lanes) | scalar: identical numbers; lanes_fast: approximate tanh/cos (not identical)
  math: libm                 # libm (the C library's tanh/sin/cos: last bits chosen by the CPU's features) | portable (the same numbers on every machine; docs/semantics.md)
  progress: true

evolution:                   # the training phase (Section 3.5)
  trials: 10
  generations: 100
  target: ${oc.select:task.max_return,null}   # an evolutionary trial stops once its best fitness reaches this (nothing can beat it): the task's best possible return (cart pole: its cap), null (never stop) elsewhere
  select: best_ever          # the final rule: best_ever (the best single training evaluation, the paper's "best performing individual") | validated (the best of each trial's candidates re-run on fresh trials; docs/semantics.md)
  validation:                # select=validated: each trial's `candidates` best distinct rules by training fitness, re-run on `trials` fresh trials
    candidates: 10
    trials: 3
    episodes: ${evaluation.episodes}   # the test's horizon by default (conf/evolution_task/cart_pole.yaml: a shorter one)
    last: ${evaluation.last}           # scored on the test's last episodes
    mode: sampled            # sampled (fresh trials) | expected (the exact expectation over the tie-break branches)

ray:
  address: null              # null: start a local Ray; "auto": join a running cluster
  chunks: null               # population chunks per generation; null = number of Ray CPUs

hydra:
  run:
    dir: outputs/${agent.name}/${task.name}/${dirname:${hydra:job.override_dirname}}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${agent.name}/${task.name}/${dirname:${hydra:job.override_dirname}}
  help:
    app_name: plasticrl
    header: |
      plasticrl: evolved nonlinear local RL rules (the paper's protocol), SARSA(lambda) baseline, reproduction.

      Examples:
        plasticrl agent=rule agent.weights=paper task=acrobot     test a Table 4 rule (30 trials x 1000 episodes)
        plasticrl task=acrobot optimizer=cosyne rule=eq2 seed=3   evolve, then test the gen-0 and best rules
        plasticrl agent=sarsa task=cart_pole observability=full   the SARSA(lambda) baseline
        plasticrl +experiment=reproduce_quick                     every table and figure, reduced budget
        plasticrl -m task=mountain_car,acrobot seed=0,1           a sweep (hydra/launcher=local: parallel)
        plasticrl +reading=onehot3 task=cart_pole                 a named reading (conf/reading: output_major, bias_first, input_major = the default, onehot3; departures: expected, horizon, sync, sync_horizon, sync_expected, input_expected)
        plasticrl +experiment=study                               readings x tasks x seeds at the paper's scale, resumable (make study)
        plasticrl +experiment=transfer transfer.missing=table4    rules tested on every task; +experiment=general: one rule for all
      Outputs: outputs/<agent>/<task>/<overrides>/ (online.parquet, evolution.parquet, rule_*.json).
      Fitness is maximised. Readings the paper leaves open: policy.* and rule.* (docs/semantics.md).
      task.fitness.mode=sampled|expected (Section 3.5's trials, or the exact expectation over tie-break branches);
      evaluation.memo (copy repeated branches) and evaluation.kernel=lanes|scalar give identical numbers;
      evaluation.math=portable gives the same numbers on every machine (libm's depend on the CPU).
    footer: |
      Print the composed config without running: plasticrl --cfg job [overrides]. Hydra's own options: --hydra-help.
  callbacks:
    sweep_summary:             # after a -m sweep: the jobs run and those that failed
      _target_: plasticrl.cli.SweepSummary
  job:
    name: plasticrl
    chdir: false
    config:
      override_dirname:
        exclude_keys: [agent, task, threads, evaluation.progress, evaluation.backend, evaluation.memo, ray.address, ray.chunks]
