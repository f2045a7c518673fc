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
#                               find $I -name plasticrl.runtime.lock -delete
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
# Session 14, on the same machine as session 13 (its outputs/ still there), resumed from a worktree of 32278ab. Found:
# session 13 had removed the wrong profile cells from inflight/ but not from this machine's outputs/, so the resumed
# run took .profile/s0 and s1 (2-action cart pole, Gen 0 238.1 / 243.8) as finished, and .profile/s2, whose
# checkpoint held trials 0-4 trained on 2 actions, finished its trials 5-9 on 3 actions (generation 0 of trials 0-4:
# 169.0, 209.0, 155.0, 244.2, 176.6 against 201.47, 120.73, 1229.07, 803.6, 494.73 on the fixed code, trials 5-9
# equal; /work/runs/g0/gen0.py). All three and profile/online.parquet were removed (kept aside, not committed) and
# the profile reruns from the start; the profile row it had logged in parts.csv (985.4 s: s2's mixed run) was removed
# too, so cost.csv counts only the rerun. b979705 makes such a cell impossible to take: a checkpoint records a digest of the
# task the kernels simulate and a finished cell or checkpoint of another task is refused.
# The profile's seed 0 rerun from the start equals the study's onehot3 seed 0: Gen 0 349.963, test 40,012.755.
# Session 15, the same machine: resumed from a worktree of 1e6a944, then (after 14 minutes, cart pole's sarsa_full
# restarting once more) of ed7886b, where SARSA's test phase runs in saved chunks of trials: cart pole's sarsa_full
# (30 x 1000 episodes at the 100,000-step cap, 4,738 s) had kept no checkpoint and had been lost twice. The run
# ended at 21:02 UTC ("sweep: 5 job(s) in outputs/reproduce/paper, 0 failed"); inflight/ was removed, and this
# folder's report, tables and figures were written by
#   python -m plasticrl.report redraw outputs/reproduce/paper docs/results/reproduce/paper
# Every evolved cell equals the study's run of the same settings (docs/semantics.md, "make reproduce at the
# paper's scale": the generated comparison over table2_seeds.csv and docs/results/study/cells.csv).

# Run 2 (issue 34, started in session 19 on a5e4112, from a git worktree, nice 19, autogroup nice 19): the same
# reproduction under the candidate protocol, whose cells decide the default by the criterion of docs/semantics.md
# ("Choosing the default protocol"). The committed tables above stay the reproduction of the default until then.
#   $PL +experiment=reproduce agent.seeds=3 hydra/launcher=local threads=1 \
#       evolution.select=validated optimizer.scheme=cosyne11 \
#       task=ns_mountain_car,cart_pole,mountain_car,acrobot,mountain_car_vp
# Its state travels between machines as run 1's did, in a folder of its own:
#   save:    I=docs/results/reproduce/paper/inflight2; rm -rf $I && cp -r outputs/reproduce/paper $I &&
#            find $I -name plasticrl.runtime.lock -delete
#   restore: mkdir -p outputs/reproduce/paper && cp -rn docs/results/reproduce/paper/inflight2/. outputs/reproduce/paper/
