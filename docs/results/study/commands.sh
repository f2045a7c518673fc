#!/usr/bin/env bash
# The study (issue "The reproduction as a study"), as it ran here (2 cores, session 5). Every cell is one folder
# outputs/study*/<task>/<reading>/s<seed>/ and one command (cells.csv's `command` column); rerunning skips what
# is done, and a cell that stopped resumes from its checkpoint. `threads` changes no number (tested).
# Summaries: python -m plasticrl.report.study outputs/study outputs/study_reduced --out docs/results/study
#   (cells.csv, readings.csv, study.md); then `make report` redraws the docs' tables from cells.csv.
set -u
cd "$(dirname "$0")/../../.."
PL=${PL:-.venv/bin/plasticrl}
# 0. The cells that docs/results/fitness_mode/commands.sh had made (its "sampled" = the default reading, and
#    "expected") were copied into outputs/study/<task>/{default,expected}/s<seed>/ first: the same commands. Those
#    whose run id predates a later config key were tested again by step 1 (their training reused from the checkpoint).
# 1. mountain car and acrobot x every reading x seeds 0-2 at the paper's scale (10 x 100 generations, 30 x 1000
#    testing); stopped during seed 1 and continued by steps 2 and 6 (expected, the costly departure, not rerun:
#    mountain car has seeds 0-3 and acrobot 0-1 from step 0)
$PL +experiment=study seed=0,1,2
# Two queues then ran side by side, one thread each:
# queue A
$PL +experiment=study seed=1,2 +reading=default,bias_first,input_major,onehot3,sync threads=1
$PL +experiment=study seed=3,4 +reading=default,bias_first,input_major,onehot3,sync threads=1
# queue B: cart pole and NS mountain car at reduced budgets (the paper's scale does not fit 2 cores in a session):
#    cart pole 3 x 100 generations with every episode capped at 2000 steps (training and testing);
#    NS mountain car 1 x 20 generations (30 x 3000 testing); and the sync fitness variants (issue "synchronous rules")
$PL +experiment=study task=cart_pole +reading=default,onehot3,sync,bias_first seed=0 evolution.trials=3 task.max_steps=2000 \
    threads=1 hydra.sweep.dir=outputs/study_reduced
$PL +experiment=study seed=0 +reading=sync_horizon threads=1
$PL +experiment=study task=ns_mountain_car +reading=default,onehot3,sync,bias_first seed=0 evolution.trials=1 \
    evolution.generations=20 threads=1 hydra.sweep.dir=outputs/study_reduced
$PL +experiment=study seed=0 task=mountain_car +reading=sync_expected threads=1
$PL +experiment=study seed=1,2 +reading=sync_horizon threads=1
$PL +experiment=study task=cart_pole +reading=default,onehot3,sync,bias_first seed=1,2 evolution.trials=3 task.max_steps=2000 \
    threads=1 hydra.sweep.dir=outputs/study_reduced
