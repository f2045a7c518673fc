# SARSA(lambda) on mountain_car: Appendix A, Table 3, per observability (window_action: the previous action joins the features).
# traces: accumulating (the paper) | replacing (Sutton's demo); index: hashed (Sutton's hash_UNH into agent.memory slots) | exact (one slot per tile).
# Chosen with the task (conf/config.yaml: optional sarsa: ${task}); agent=sarsa and the reproduction read sarsa.<observability>.
full: {alpha: 0.2, gamma: 1.0, lambda_: 0.9, epsilon: 0.0, tilings: 12, intervals: 16, window: 0, traces: accumulating, index: hashed}
partial: {alpha: 0.2, gamma: 1.0, lambda_: 0.9, epsilon: 0.0, tilings: 20, intervals: 16, window: 1, window_action: true, traces: accumulating, index: hashed}
