#!/usr/bin/env bash
# Issue "Branch-exact trials", experiment: Section 3.5's sampled fitness against the exact expected fitness,
# at the paper's scale (10 evolutionary trials x 100 generations, 30 x 1000 testing, last 200), default reading,
# 5 seeds, mountain car and acrobot. Resumable: rerun continues each run from its checkpoint.
# Summaries: python docs/results/fitness_mode/summarise.py -> docs/results/fitness_mode/summary.csv
set -u
cd "$(dirname "$0")/../../.."
PL=${PL:-.venv/bin/plasticrl}
for seeds in 0 1 2 3 4; do  # one seed of every cell, then the next
 for task in mountain_car acrobot; do
  for mode in sampled expected; do
    for seed in $seeds; do
      out=outputs/experiments/fitness_mode/${task}_${mode}_s${seed}
      [ -f "$out/online.parquet" ] && continue
      /usr/bin/time -f "%e" -o "$out.time" $PL task=$task task.fitness.mode=$mode seed=$seed evaluation.progress=false \
        hydra.run.dir=$out > "$out.log" 2>&1 || echo "failed: $out"
    done
  done
 done
done
