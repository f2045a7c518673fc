# SARSA(lambda) on the pendulum (agent=sarsa): the tile coder covers the observation's [-1, 1] per variable
# (task.observation's center and half_range are the tile ranges). Not tuned: Table 3's mountain car settings.
full: {alpha: 0.2, gamma: 1.0, lambda_: 0.9, epsilon: 0.0, tilings: 12, intervals: 16, window: 0, traces: accumulating, index: hashed}
partial: {alpha: 0.2, gamma: 1.0, lambda_: 0.9, epsilon: 0.0, tilings: 20, intervals: 16, window: 1, window_action: true, traces: accumulating, index: hashed}
