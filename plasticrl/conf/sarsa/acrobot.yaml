# SARSA(lambda) on acrobot: Appendix A, Table 3, per observability (window_action: the previous action joins the features).
# Chosen with the task (conf/config.yaml: optional sarsa: ${task}); agent=sarsa and the reproduction read sarsa.<observability>.
full: {alpha: 0.2, gamma: 1.0, lambda_: 0.9, epsilon: 0.0, tilings: 12, intervals: 16, window: 0, traces: accumulating, index: hashed}
partial: {alpha: 0.2, gamma: 1.0, lambda_: 0.9, epsilon: 0.0, tilings: 12, intervals: 16, window: 1, window_action: false, traces: accumulating, index: hashed}
