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

# Run 3 (sessions 17-19's NS runs were lost with their machines; restarted in session 20 on dd0a347, from a worktree,
# three at a time on two cores, nice 19): the NS rows, seeds 0-2, under validated + cosyne11, as run 2's command.
# Their state travels with the repository until they finish:
#   save:    I=docs/results/protocol/inflight; rm -rf $I && mkdir -p $I && cp -r outputs/issue34/ns_mountain_car $I/ &&
#            find $I -name plasticrl.runtime.lock -delete
#   restore: mkdir -p outputs/issue34 && cp -rn docs/results/protocol/inflight/. outputs/issue34/
# then the command above for each seed: training resumes from its checkpoint. A checkpoint here also resumes inside
# the reproduction's cell (outputs/reproduce/paper/ns_mountain_car/evolve, evolve_s1, evolve_s2): the two configs'
# config_hash is the same (their run_id differs, so finished tables are not moved, only checkpoints).
# When they finish, their rows join the committed cells.csv and protocol.md is redrawn (the criterion then judges
# cosyne11 + validated on all four tasks):
#   python -m plasticrl.report protocol docs/results/protocol/cells.csv --add outputs/issue34 \
#       --seeds docs/results/reproduce/paper/table2_seeds.csv
