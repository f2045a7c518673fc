# An optimiser from outside the package: examples/optimizers/hill_climber.py, found beside this config folder
# (or on PYTHONPATH) by its module name. Every key but name and module is a keyword of its Optimizer.
#   plasticrl --config-dir examples/optimizers/conf optimizer=hill_climber task=mountain_car
name: hill_climber
module: hill_climber
population: 16
sigma: 0.1
init_range: [-1.0, 1.0]
