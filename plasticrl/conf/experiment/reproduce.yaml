# @package _global_
# `make reproduce` = `plasticrl +experiment=reproduce`: the paper's scale (Section 3.5), every task, then the report.
# Tens of core-hours (cart pole and NS mountain car training). Rerun to resume; for a cluster add
# hydra/launcher=submitit_slurm (pip install -e '.[slurm]') or evaluation.backend=ray ray.address=auto.
defaults:
  - override /agent: reproduce
  - _self_
budget: paper
evaluation:
  progress: false
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/reproduce/${budget}
    subdir: ${task.name}
  sweeper:
    params:
      task: mountain_car,acrobot,cart_pole,ns_mountain_car,mountain_car_vp
  callbacks:
    report:
      _target_: plasticrl.report.callback.ReportCallback
