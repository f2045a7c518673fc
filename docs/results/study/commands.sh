#!/usr/bin/env bash
# The study (issue "The reproduction as a study"), as it ran here (2 cores, session 5). Every cell is one folder
# outputs/study*/<task>/<reading>/s<seed>/ and one command (cells.csv's `command` column, checked by
# tests/test_study.py to compose to the run id the cell's tables carry); rerunning skips what is done with the same
# run id, tests again what has another, and resumes a cell that stopped from its checkpoint. `threads` changes no
# number (tested). Summaries:
#   python -m plasticrl.report study outputs/study outputs/study_reduced --out docs/results/study
#   make report        # redraws the docs' tables from cells.csv
# To run the whole grid again from nothing, the steps below in order (or `make study` for the paper-scale part).
set -u
cd "$(dirname "$0")/../../.."
PL=${PL:-.venv/bin/plasticrl}
# 0. The runs docs/results/fitness_mode/commands.sh had made (its "sampled" = the output-major reading, and
#    "expected") were copied into outputs/study/<task>/{output_major,expected}/s<seed>/: the same configs.
# 1. mountain car and acrobot x the readings x seeds 0-2 at the paper's scale (10 x 100 generations, 30 x 1000
#    testing). It ran as `plasticrl +experiment=study seed=0,1,2` while the default was output-major order (its
#    cells were then named "default"); when the criterion chose input-major order, those folders became
#    output_major (configs identical: the preset pins what was the default). expected, the costly departure, was
#    not rerun past what step 0 had (mountain car seeds 0-3, acrobot 0-1).
$PL +experiment=study seed=0,1,2 +reading=output_major,bias_first,input_major,onehot3,sync threads=1
# 2. Cells whose tables carried a run id from before a config change were tested again (training reused from the
#    finished checkpoint; identical numbers, compared cell by cell): the commands printed by
#    python -m plasticrl.report study outputs/study outputs/study_reduced --commands
# 3. cart pole and NS mountain car at reduced budgets (the paper's scale does not fit 2 cores in a session):
#    cart pole 3 x 100 generations with every episode capped at 2000 steps (training and testing);
#    NS mountain car 1 x 20 generations (30 x 3000 testing). These ran before evolution.target existed (every
#    trial ran all its generations): today's equivalent adds evolution.target=null (cells.csv's commands do)
$PL +experiment=study task=cart_pole +reading=output_major,input_major,onehot3,sync,bias_first seed=0 evolution.trials=3 \
    task.max_steps=2000 evolution.target=null threads=1 hydra.sweep.dir=outputs/study_reduced
$PL +experiment=study task=ns_mountain_car +reading=input_major,output_major,sync,onehot3 seed=0 evolution.trials=1 \
    evolution.generations=20 threads=1 hydra.sweep.dir=outputs/study_reduced
# 4. issue "synchronous rules": does a fitness that sees more close sync's train/test gap?
$PL +experiment=study seed=0 +reading=sync_horizon threads=1
$PL +experiment=study seed=0 task=mountain_car +reading=sync_expected threads=1
# 5. as far as the session allowed (cells.csv lists what finished): seeds 3-4 at the paper's scale, more seeds of
#    the sync horizon and of cart pole
$PL +experiment=study seed=3,4 +reading=output_major,bias_first,input_major,onehot3,sync threads=1
$PL +experiment=study seed=1,2 +reading=sync_horizon threads=1
$PL +experiment=study task=cart_pole +reading=input_major,output_major,onehot3,sync seed=1,2 evolution.trials=3 \
    task.max_steps=2000 evolution.target=null threads=1 hydra.sweep.dir=outputs/study_reduced
# 6. the session's last minutes: seed 4 of mountain car's readings, acrobot's sync seed 3 (resumed) and seed 4
$PL +experiment=study seed=4 task=mountain_car +reading=bias_first,input_major,onehot3,sync threads=1
$PL +experiment=study seed=3 task=acrobot +reading=sync threads=1
$PL +experiment=study seed=4 task=acrobot +reading=input_major,output_major,bias_first threads=1
# 7. session 6 (issue 20): cart pole and NS mountain car at the paper's scale (10 x 100, cap 100,000 / 5 x 350),
#    evolution.target at cart pole's cap; two queues of one thread each, niced, one cell after another
$PL +experiment=study task=cart_pole +reading=onehot3 seed=0 threads=1
$PL +experiment=study task=cart_pole +reading=default seed=0 threads=1   # the uniform default; in cells.csv as input_major, the study's name for it (same config, same run id)
# 8. session 7 (issue 20): the same queue, resumed from the checkpoints of session 6 (/work/runs/queue.sh: each cell
#    in turn, nice 19, one thread); then cells.csv updated in place from outputs/study (new cells appended)
$PL +experiment=study task=cart_pole +reading=onehot3 seed=1 threads=1
$PL +experiment=study task=cart_pole +reading=default seed=1 threads=1    # in cells.csv as input_major (same config, same run id)
#    the NS cell (ns_mountain_car default seed 0) was paused with SIGTERM at trial 6 of 10 (its checkpoint resumes) so that
#    the single-protocol candidate could run: input-major order with the expected fitness (a labelled departure)
$PL +experiment=study task=mountain_car +reading=input_expected seed=0 threads=1
$PL +experiment=study task=mountain_car +reading=input_expected seed=1 threads=1
$PL +experiment=study task=mountain_car +reading=input_expected seed=2 threads=1
$PL +experiment=study task=cart_pole +reading=default seed=2 threads=1    # in cells.csv as input_major
# 9. session 8 (issue 20): the machine was new (session 7's checkpoints were gone), so these ran from the start:
#    two queues, each cell in turn, nice 19, one thread (the previous kernels); then
#    python -m plasticrl.report study outputs/study && python docs/results/study/merge.py outputs/study/cells.csv
$PL +experiment=study task=cart_pole +reading=onehot3 seed=2 threads=1
$PL +experiment=study task=acrobot +reading=input_expected seed=0 threads=1
$PL +experiment=study task=acrobot +reading=input_expected seed=1 threads=1
$PL +experiment=study task=acrobot +reading=input_expected seed=2 threads=1
#    then (cart pole finished; the NS cells unfinished at the session's end: each NS cell's checkpoint (100-200 KB: the optimiser's
#    state and the tables so far, numbers and JSON only) is committed under docs/results/study/inflight/<task>/<reading>/s<seed>/
#    so that a later session on a new machine resumes it instead of starting over):
#      mkdir -p outputs/study/<task>/<reading>/s<seed> && cp docs/results/study/inflight/<task>/<reading>/s<seed>/checkpoint.npz "$_"
#      $PL +experiment=study task=<task> +reading=<reading> seed=<seed> threads=1
#    (a checkpoint of other training settings is refused, not resumed)
$PL +experiment=study task=cart_pole +reading=input_expected seed=0 threads=1   # finished (seeds 0-2, on the current kernels)
$PL +experiment=study task=cart_pole +reading=input_expected seed=1 threads=1
$PL +experiment=study task=cart_pole +reading=input_expected seed=2 threads=1
$PL +experiment=study task=ns_mountain_car +reading=output_major seed=0 threads=1
$PL +experiment=study task=ns_mountain_car +reading=default seed=0 threads=1   # in cells.csv as input_major
# 10. session 10 (issue 20): the machine was new; both NS cells resumed from their committed in-flight checkpoints
#     (docs/results/study/inflight/, copied into outputs/study/<task>/<reading>/s<seed>/ first), two queues of one
#     thread each, nice 19, run from a git worktree of the session's first commit (/work/runs/queue.sh); then
#     python -m plasticrl.report study outputs/study && python docs/results/study/merge.py outputs/study/cells.csv
$PL +experiment=study task=ns_mountain_car +reading=default seed=0 threads=1   # resumed at trial 8, gen 8; in cells.csv as input_major
$PL +experiment=study task=ns_mountain_car +reading=output_major seed=0 threads=1   # resumed at trial 4, gen 80
#     Figure 2A (and Figure 1) from each finished NS cell's own rules, copied to docs/results/study/figures/:
#     python -m plasticrl.report outputs/study/ns_mountain_car/<reading>/s0   (writes figure2a.png, figure1.png there)
#     (both s0 cells finished, so their in-flight checkpoints were removed from docs/results/study/inflight/ in session 11;
#     a run from scratch gives the same tables as the resumed one)
# 11. session 11 (issue 20): a new machine; the s1 and s2 NS cells started from scratch (the s1 checkpoints of session 10
#     were not committed and were lost), two queues of one thread each, nice 19, from a git worktree of d34e442
#     (/work/runs/queue.sh: queue D = default s1 then s2; queue F = output_major s1 then s2)
$PL +experiment=study task=ns_mountain_car +reading=default seed=1 threads=1
$PL +experiment=study task=ns_mountain_car +reading=output_major seed=1 threads=1
$PL +experiment=study task=ns_mountain_car +reading=default seed=2 threads=1
$PL +experiment=study task=ns_mountain_car +reading=output_major seed=2 threads=1
#     then python -m plasticrl.report study outputs/study && python docs/results/study/merge.py outputs/study/cells.csv
#     and Figure 2A / Figure 1 of each finished s1 cell, copied to docs/results/study/figures/*_s1.png:
#     python -m plasticrl.report outputs/study/ns_mountain_car/<reading>/s1
#     seed 2 likewise (Figure 2A / Figure 1 as docs/results/study/figures/*_s2.png); then the single-protocol candidate
#     on NS, two queues (D2, F2), carried over as checkpoints if unfinished at the session's end:
$PL +experiment=study task=ns_mountain_car +reading=input_expected seed=0 threads=1
$PL +experiment=study task=ns_mountain_car +reading=input_expected seed=1 threads=1
# 12. session 12 (issue 20): the same machine as session 11; both cells resumed from the checkpoints session 11 left
#     in outputs/ (a little past the committed in-flight copies, which queue.sh copies only where outputs/ has none),
#     two queues (G, H) of one thread each from the
#     worktree of d34e442, at nice 19 and autogroup nice 19 (echo 19 > /proc/self/autogroup: with the kernel's
#     autogroups, a setsid'd process at nice 19 still takes an equal share of the CPU from other sessions); then
#     python -m plasticrl.report study outputs/study && python docs/results/study/merge.py outputs/study/cells.csv
#     and Figure 2A / Figure 1 of each: python -m plasticrl.report outputs/study/ns_mountain_car/input_expected/s<seed>
#     (copied to docs/results/study/figures/*_ns_mountain_car_input_expected_s<seed>.png); the finished cells'
#     in-flight checkpoints removed from docs/results/study/inflight/
$PL +experiment=study task=ns_mountain_car +reading=input_expected seed=0 threads=1   # resumed at trial 5
$PL +experiment=study task=ns_mountain_car +reading=input_expected seed=1 threads=1   # resumed at trial 4
#     a check of the committed cart pole default seed 0 (best fitness 510 in trial 7): that trial alone, on this
#     main and on 072e16a (PYTHONPATH=<a worktree of 072e16a>; there rule.size(n) was rule_size(form, window)),
#     gives 174.13 on both, as make reproduce's seed 0 did (docs/results/reproduce/paper/inflight/cart_pole/evolve/):
#     python docs/results/study/one_trial.py cart_pole input_major 0 7
# 13. session 13: the cart pole default seed 0 rerun (the committed cell of session 7 did not reproduce), one
#     thread beside the paper-scale reproduction, from a worktree of e84084b (/work/runs/cell.sh), into its own
#     sweep folder; its evolution.parquet equals make reproduce's seed 0 in every column but wall_s; then
#     python docs/results/study/merge.py /work/runs/cell/cells.csv && python -m plasticrl.report docs
$PL +experiment=study task=cart_pole +reading=input_major seed=0 threads=1 hydra.sweep.dir=/work/runs/cell
