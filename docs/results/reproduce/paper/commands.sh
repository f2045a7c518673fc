#!/usr/bin/env bash
# `make reproduce` at the paper's scale (issue 20, item 5), as it is being run here: 3 seeds (agent.seeds=3: 5 do not
# fit the sessions of this machine, about 9 core-hours at 3 seeds from the study's measured walls), two tasks at a
# time (Hydra's joblib launcher, one numba thread each), the two long tasks first. Rerunning the same command resumes:
# finished parts are skipped, training resumes from its checkpoint, a test phase from its finished chunks.
PL="python -m plasticrl.cli"
$PL +experiment=reproduce agent.seeds=3 hydra/launcher=local threads=1 \
    task=cart_pole,ns_mountain_car,mountain_car,acrobot,mountain_car_vp
# Session 12 ran it from a git worktree of d8e6b50 at nice 19 and autogroup nice 19 (/work/runs/repro.sh), after
# 8 minutes on a7673ab (those minutes' training is in evolution.parquet's wall_s; parts.csv begins with d8e6b50).
# Session 13 resumed it on e84084b, then found that CMA-CoSyNe's step size had taken numpy's AVX-512 exp on these
# machines (docs/semantics.md, "Determinism across machines"): cart pole's parts so far (the default's three seeds,
# tested at 336.8, 313.5 and 324.8, and the profile's seed 0 in flight) were set aside and cart pole started again
# on bfeb8ef, where the optimiser takes libm's exp; NS, mountain car and acrobot (CoSyNe) resumed as they were.
# From bfeb8ef on, each task folder's provenance.jsonl says what every invocation ran on.
#
# A machine lasts about one session, so the run's state travels with the repository while it is unfinished:
#   save (at a session's end):  I=docs/results/reproduce/paper/inflight; rm -rf $I && cp -r outputs/reproduce/paper $I &&
#                               find $I -name plasticrl.lock -delete
#   restore (on a new machine): mkdir -p outputs/reproduce/paper && cp -rn docs/results/reproduce/paper/inflight/. outputs/reproduce/paper/
# then the command above. The state is checkpoints (numbers and JSON), the finished parts' parquet tables and rule
# files, and each task's .hydra config: nothing that executes. When the run ends, inflight/ is removed and the
# report, table2.csv, cost.csv and the figures are committed here instead.
# Found at the end of session 13 and fixed then (the profile's task is built from its own config; test_reproduce
# compares a profile cell with the plain +reading=onehot3 run): the profile part had built its evolve jobs on the default config's
# task (agents/reproduce.py, `evolve.prepare(..., task)`), so a reading that changes the task itself (onehot3:
# task.physics.n_actions=3) ran cart pole's profile with 2 actions. Its .profile/ cells (s0: test 12.4, Gen 0
# 238.2, against the study's onehot3 s0: 40,012.8, Gen 0 350.0) are not the profile's: remove inflight/cart_pole/.profile
# and rerun on the fixed code. NS seed 0 (CoSyNe) finished
# equal to the study's cell: test -239.228, Gen 0 -334.5, best -227.19.
