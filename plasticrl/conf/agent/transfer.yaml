# @package _global_
# The transfer matrix (plasticrl.jobs.transfer): every task-specific rule tested on every task (Section 3.4's
# testing phase), on one scale (plasticrl.analysis.scale: 0 = Table 2's Gen 0 level, 1 = the task's best known level).
agent:
  name: transfer
evaluation:                  # null: each test task's own Section 3.4 length (1000 / last 200; NS 3000 / last 500)
  episodes: null
  last: null
transfer:
  tasks: [mountain_car, acrobot, cart_pole, ns_mountain_car]   # test tasks (the matrix's columns)
  rules_dir: outputs/reproduce/paper                           # where `plasticrl +experiment=reproduce` leaves each task's rules
  rules:                     # the task-specific rules (rows): task -> rule file; null leaves the row out
    mountain_car: ${transfer.rules_dir}/mountain_car/evolve/rule_final.json
    acrobot: ${transfer.rules_dir}/acrobot/evolve/rule_final.json
    cart_pole: ${transfer.rules_dir}/cart_pole/evolve/rule_final.json
    ns_mountain_car: ${transfer.rules_dir}/ns_mountain_car/evolve/rule_final.json
  missing: error             # a rule file that is not there: error (one line naming it) | table4 (Table 4's rule, rule_source=table4)
  extra: {}                  # more rules tested on every task: label -> rule file (e.g. +transfer.extra.general=<run>/rule_final.json)
  test_max_steps: null       # episode cap while testing, min(task's max_steps, this); null = the tasks' own (cart pole 100k)
