# @package _global_
# `plasticrl +experiment=transfer`: the transfer matrix of the task-specific rules (30 x 1000 test trials,
# 3000 for NS; last 200 / 500), transfer.parquet, a heatmap and report.md. Without reproduction runs in
# transfer.rules_dir, add transfer.missing=table4 to test Table 4's rules (labelled rule_source=table4).
defaults:
  - override /agent: transfer
  - _self_
evaluation:                  # again after the task's own evaluation_task (task=ns_mountain_car): every test task keeps its own length
  episodes: null
  last: null
hydra:
  run:
    dir: outputs/transfer/${dirname:${hydra:job.override_dirname}}
