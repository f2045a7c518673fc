"""One evolutionary trial of a study cell, alone: its best training fitness after the cell's generations.

A cell's trials are independent (trial k's optimiser draws from ``[seed, k]``, its fitness episodes from
``(seed, trial, calls)``), so one trial can be checked without the trials before it. Built from the training job's
own pieces (``plasticrl.jobs.evolve``). Usage, from a checkout (``PYTHONPATH=<checkout>`` for another commit's code):

    python docs/results/study/one_trial.py TASK READING SEED TRIAL
"""

import sys
import time

import numpy as np

from plasticrl.jobs.common import make_simulator, rule_settings
from plasticrl.jobs.evolve import Fitness, make_backend, make_optimizer
from plasticrl.config import compose, config_int
from plasticrl.kernels.envs import build_task

task_name, reading, seed, k = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
cfg = compose(["+experiment=study", f"task={task_name}", f"+reading={reading}", f"seed={seed}", "threads=1"])
task, rule = build_task(cfg.task, str(cfg.observability)), rule_settings(cfg)
opt = make_optimizer(cfg.optimizer, rule.size(task.n_synapses), np.random.default_rng([seed, k]))
fit = Fitness(make_backend(cfg, make_simulator(cfg, task, rule)), config_int(cfg, "task.fitness.trials"),
              config_int(cfg, "task.fitness.episodes"), config_int(cfg, "task.fitness.last"), seed, k,
              cfg.task.fitness.mode, config_int(cfg, "task.fitness.max_branches"), cfg.evolution.target)
t0 = time.perf_counter()
while opt.generation < config_int(cfg, "evolution.generations") and not fit.at_target:
    opt.run_generation(fit)
print(f"{task_name} {reading} seed {seed} trial {k}: best {opt.best_f:.2f} after {opt.generation} generations "
      f"({time.perf_counter() - t0:.1f} s)")
