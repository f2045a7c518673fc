# Eq. 1 with histories in a moving window of `window` steps -> 4 * window + 4 weights.
defaults: [eq3]
name: eq1
form: 1
window: 3
share: all                   # all: one rule for every synapse (the paper) | layer: one per layer of a deep policy (task=gym)
