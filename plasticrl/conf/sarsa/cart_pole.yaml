# SARSA(lambda) on cart_pole: Appendix A, Table 3, per observability (window_action: the previous action joins the features).
# Chosen with the task (conf/config.yaml: optional sarsa: ${task}); agent=sarsa and the reproduction read sarsa.<observability>.
full: {alpha: 0.9, gamma: 1.0, lambda_: 0.7, epsilon: 0.01, tilings: 10, intervals: 16, window: 0, q_init: 10000.0, traces: accumulating, index: hashed}   # q_init: not in Table 3, see docs/semantics.md
partial: {alpha: 0.3, gamma: 1.0, lambda_: 0.9, epsilon: 0.1, tilings: 12, intervals: 16, window: 1, window_action: true, traces: accumulating, index: hashed}
