#!/usr/bin/env bash
# Issue "The reproduction as a study", item 5: full-state SARSA(lambda) on mountain car (Table 3's settings),
# 30 trials x 1000 episodes, traces x tile index, seeds 0 and 1. Summary: python docs/results/sarsa_index/summarise.py
set -u
cd "$(dirname "$0")/../../.."
PL=${PL:-.venv/bin/plasticrl}
for tr in accumulating replacing; do for ix in hashed exact; do for seed in 0 1; do
  out=outputs/sarsa_index/${tr}_${ix}_s$seed
  [ -f "$out/online.parquet" ] || $PL agent=sarsa task=mountain_car observability=full sarsa.full.traces=$tr \
      sarsa.full.index=$ix seed=$seed evaluation.progress=false hydra.run.dir=$out
done; done; done
