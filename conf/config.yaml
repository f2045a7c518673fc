# plasticrl: the top-level config. Every value the paper states is a default here or in a group.
defaults:
  - task: mountain_car
  - agent: evolve
  - optimizer: paper         # the paper's choice for the task (CoSyNe; CMA-CoSyNe for cart pole)
  - rule: eq3
  - _self_

seed: 0
observability: partial       # partial (velocities removed) | full
threads: null                # numba threads; null = all cores

policy:                      # Section 2.1, and the readings the paper leaves open (docs/semantics.md)
  init_weight: 1.0
  argmax: net                # net (argmax over the net input) | activation (over tanh)
  order: output              # synapse order the rule visits: output-major | input-major
  bias_position: last        # bias synapse last | first within that order
  reset_state: true          # policy's recurrent activations reset to 0 at each episode start
  output: tanh               # output layer after the argmax: tanh (all keep tanh) | winner (winner's tanh, 0 elsewhere) | onehot

evaluation:                  # the testing phase (Section 3.4)
  trials: ${task.test.trials}
  episodes: ${task.test.episodes}
  last: ${task.test.last}
  backend: local             # local (numba prange) | ray
  progress: true

evolution:                   # the training phase (Section 3.5)
  trials: 10
  generations: 100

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
      Outputs: outputs/<agent>/<task>/<overrides>/ (online.parquet, evolution.parquet, rule_*.json).
      Fitness is maximised. Readings the paper leaves open: policy.* and rule.* (docs/semantics.md).
    footer: |
      Print the composed config without running: plasticrl --cfg job [overrides]. Hydra's own options: --hydra-help.
  job:
    name: plasticrl
    chdir: false
    config:
      override_dirname:
        exclude_keys: [agent, task, threads, evaluation.progress, evaluation.backend, ray.address, ray.chunks]
