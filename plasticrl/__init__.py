"""plasticrl: evolved nonlinear local reinforcement-learning rules, reproduced in numba."""

__version__ = "0.1.0"
