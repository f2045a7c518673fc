# @package _global_
# One rule for several tasks (plasticrl.jobs.general): one CoSyNe population whose fitness is the mean over
# general.tasks of each task's normalised Section 3.5 fitness (plasticrl.analysis.scale), then the best rules of
# generation 0 and of the run tested on every task (Section 3.4). general.holdout leaves one task out of training.
agent:
  name: general
evaluation:                  # null: each test task's own Section 3.4 length (1000 / last 200; NS 3000 / last 500)
  episodes: null
  last: null
general:
  tasks: [mountain_car, acrobot, cart_pole, ns_mountain_car]   # trained on (less the holdout) and tested on
  holdout: null              # a task of general.tasks left out of training and tested only (leave-one-out)
  train_max_steps: 2000      # episode cap during training, min(task's max_steps, this): cart pole 100k -> 2000
  test_max_steps: null       # episode cap while testing; null = the tasks' own (cart pole 100k)
  fitness:                   # Section 3.5's fitness per task; null = the task's own (task.fitness of conf/task/<task>.yaml)
    mountain_car: {trials: null, episodes: null, last: null}
    acrobot: {trials: null, episodes: null, last: null}
    cart_pole: {trials: null, episodes: null, last: null}
    ns_mountain_car: {trials: null, episodes: null, last: null}
  fitness_floor: null        # clip each task's normalised fitness below at this value; null = no clipping
  compare: null              # a transfer.parquet (+experiment=transfer) whose task-specific rules the report sets beside
