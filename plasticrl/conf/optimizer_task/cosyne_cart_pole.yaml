# Section 3.5's pole-balancing settings, also for the CoSyNe comparison of Section 3.3 (3 of 10 trials solved).
population: 80
mutation_prob: 0.4
mutation_scale: 0.4
