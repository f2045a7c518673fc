#!/usr/bin/env bash
# The study (issue "The reproduction as a study"), in the order it ran here (2 cores). Every cell is one folder
# outputs/study*/<task>/<reading>/s<seed>/ and one command (cells.csv's `command` column); rerunning skips what is done.
# Summaries: python -m plasticrl.report.study outputs/study outputs/study_reduced --out docs/results/study
#   (cells.csv, readings.csv, study.md), then make report redraws the docs' tables from cells.csv.
set -u
cd "$(dirname "$0")/../../.."
PL=${PL:-.venv/bin/plasticrl}
# 1. mountain car and acrobot x every reading x seeds 0-2 at the paper's scale (10 x 100 generations, 30 x 1000 testing).
#    The cells docs/results/fitness_mode/commands.sh had made (default = its "sampled", expected) were copied in
#    first: the same commands; those whose run id predates a config key were tested again (training reused).
$PL +experiment=study seed=0,1,2
# 2. cart pole and NS mountain car at reduced budgets (the paper's scale does not fit 2 cores in a session):
#    cart pole 3 x 100 generations with every episode capped at 2000 steps (training and testing);
#    NS mountain car 1 x 20 generations (30 x 3000 testing)
$PL +experiment=study task=cart_pole +reading=default,onehot3,sync,bias_first seed=0 evolution.trials=3 task.max_steps=2000 \
    hydra.sweep.dir=outputs/study_reduced
$PL +experiment=study task=ns_mountain_car +reading=default,onehot3,sync,bias_first seed=0 evolution.trials=1 evolution.generations=20 \
    hydra.sweep.dir=outputs/study_reduced
# 3. issue "synchronous rules": does a fitness that sees more close sync's train/test gap?
$PL +experiment=study seed=0 +reading=sync_horizon,sync_expected
# 4. seeds 3 and 4 of mountain car and acrobot (expected, the costly departure, left out)
$PL +experiment=study seed=3,4 +reading=default,bias_first,input_major,onehot3,sync
# 5. more seeds of the reduced cells, then of the sync fitness variants
$PL +experiment=study task=cart_pole +reading=default,onehot3,sync,bias_first seed=1,2 evolution.trials=3 task.max_steps=2000 \
    hydra.sweep.dir=outputs/study_reduced
$PL +experiment=study task=ns_mountain_car +reading=default,onehot3,sync,bias_first seed=1,2 evolution.trials=1 evolution.generations=20 \
    hydra.sweep.dir=outputs/study_reduced
$PL +experiment=study seed=1,2 +reading=sync_horizon,sync_expected
