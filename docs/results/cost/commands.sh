#!/bin/bash
# The measured cost of one NS mountain car generation at the paper's scale (population 100, 5 x 350 fitness, the
# default reading; session 8, after the inlined kernels, commit 75ff95d): one thread, nice 19, while one study cell
# ran on the other core. ns_generations.csv is evolution.parquet's rows (wall_s per generation).
PL=${PL:-.venv/bin/plasticrl}
nice -n 19 $PL task=ns_mountain_car evolution.trials=1 evolution.generations=3 threads=1 hydra.run.dir=outputs/cost/ns
