# What `make reproduce` runs for mountain_car_vp (conf/agent/reproduce.yaml) and the reduced budget of `make reproduce-quick`.
parts: [table1]
quick: {evolution_trials: 1, generations: 1, test_trials: 5, max_steps: 1000}
profile: null   # a reading (conf/reading/) for the per-task profile column: the closest to the paper on this task (docs/semantics.md, "The study"); not the paper's setting
