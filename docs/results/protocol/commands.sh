#!/usr/bin/env bash
# Issue 34's grid at the paper's budget (10 x 100, population 200, 30 x 1000 test), as it was run in session 16:
# one command per cell, two at a time, one thread each, at nice 19; every cell resumes from its checkpoint.
# The summary: python -m plasticrl.report protocol outputs/issue34 --out docs/results/protocol
# The published rules: python -m plasticrl.zoo publish outputs/issue34
set -euo pipefail
for seed in 0 1 2 3 4; do
  for task in mountain_car acrobot; do
    for scheme in jmlr cosyne11; do
      for select in best_ever validated; do
        plasticrl task=$task optimizer.scheme=$scheme evolution.select=$select seed=$seed threads=1 \
          evaluation.progress=false hydra.run.dir=outputs/issue34/$task/${scheme}_$select/s$seed
      done
    done
  done
done

# Run 2 (session 17): cart pole and the NS mountain car under validated + cosyne11, seeds 0-2, from a worktree of
# bbdc9b2, two at a time, one thread each, nice 19; the cart pole rows of cells.csv (NS: in flight). Each:
#   plasticrl task=$task optimizer.scheme=cosyne11 evolution.select=validated seed=$seed threads=1 \
#       evaluation.progress=false hydra.run.dir=outputs/issue34/$task/cosyne11_validated/s$seed
# cells.csv and protocol.md: python -m plasticrl.report protocol ROOT --out docs/results/protocol, ROOT holding
# mountain_car/, acrobot/ (run 1) and cart_pole/ (run 2).

# protocol.md redrawn from the committed cells (no run folder), with the default's criterion (docs/semantics.md,
# "Choosing the default protocol"), today's protocol's other cells from the committed reproduction:
#   python -m plasticrl.report protocol docs/results/protocol/cells.csv --seeds docs/results/reproduce/paper/table2_seeds.csv
