# Eq. 2, the one-step "bootstrapping" form: adds pre_{t+1}, post_{t+1} -> 8 weights.
defaults: [eq3]
name: eq2
form: 2
share: all                   # all: one rule for every synapse (the paper) | layer: one per layer of a deep policy (task=gym)
