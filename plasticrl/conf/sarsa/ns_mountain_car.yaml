# SARSA(lambda) on ns_mountain_car: Appendix A, Table 3, per observability (window_action: the previous action joins the features).
# Chosen with the task (conf/config.yaml: optional sarsa: ${task}); agent=sarsa and the reproduction read sarsa.<observability>.
full: {alpha: 0.1, gamma: 1.0, lambda_: 0.95, epsilon: 0.05, tilings: 20, intervals: 16, window: 0, traces: accumulating, index: hashed}
partial: {alpha: 0.15, gamma: 1.0, lambda_: 0.95, epsilon: 0.05, tilings: 20, intervals: 16, window: 1, window_action: true, traces: accumulating, index: hashed}
