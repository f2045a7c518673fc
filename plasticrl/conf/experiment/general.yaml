# @package _global_
# `plasticrl +experiment=general`: one rule evolved on every task at once (the paper's protocol otherwise:
# CoSyNe, evolution.trials x evolution.generations, checkpoint/resume), tested on every task; report.md.
# Leave-one-out: general.holdout=<task>, or all four: plasticrl -m +experiment=general general.holdout=mountain_car,acrobot,cart_pole,ns_mountain_car
defaults:
  - override /agent: general
  - _self_
evaluation:                  # again after the task's own evaluation_task (task=ns_mountain_car): every test task keeps its own length
  episodes: null
  last: null
hydra:
  run:
    dir: outputs/general/${dirname:${hydra:job.override_dirname}}
  sweep:
    dir: outputs/general/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${dirname:${hydra:job.override_dirname}}
