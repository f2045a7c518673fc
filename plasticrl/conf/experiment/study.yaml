# @package _global_
# `make study` = `plasticrl +experiment=study`: the grid readings x tasks x seeds at the paper's scale (Section 3.5:
# 10 x 100 generations, 30 x 1000 testing), one run folder per cell:
#   outputs/study/<task>/<reading>/s<seed>/{online,evolution}.parquet, rule_*.json, checkpoint.npz
# Each cell is exactly `plasticrl task=<task> +reading=<reading> seed=<seed>` (agent=evolve). Resumable: a cell
# whose tables exist with the same settings is skipped, one that stopped continues from its checkpoint.
# Narrow or widen the grid on the command line (Hydra's sweep syntax), e.g.
#   plasticrl +experiment=study task=cart_pole,ns_mountain_car +reading=default,onehot3 seed=0,1
# Readings (conf/reading/): default (= input_major since session 5), output_major (the previous default), bias_first,
# input_major, onehot3; departures from Section 3.5: expected, horizon, sync, sync_horizon, sync_expected, input_expected.
# Parallel local jobs: hydra/launcher=local threads=1 (joblib); a cluster: hydra/launcher=slurm.
# After the sweep the readings table is written (plasticrl.report.study): outputs/study/study.md, study.csv.
evaluation:
  progress: false
hydra:
  mode: MULTIRUN
  sweep:
    dir: outputs/study
    subdir: ${task.name}/${hydra:runtime.choices.reading}/s${seed}
  sweeper:
    params:
      seed: 0,1,2,3,4
      task: mountain_car,acrobot
      +reading: output_major,bias_first,input_major,onehot3,expected,sync
  callbacks:
    study:
      _target_: plasticrl.report.study.StudyCallback
