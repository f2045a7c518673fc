# The paper's optimiser for the chosen task (task.evolution.optimizer): CoSyNe, or CMA-CoSyNe for cart pole.
defaults: [cosyne]
name: ${task.evolution.optimizer}
