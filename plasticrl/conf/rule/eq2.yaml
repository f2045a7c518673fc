# Eq. 2, the one-step "bootstrapping" form: adds pre_{t+1}, post_{t+1} -> 8 weights.
defaults: [eq3]
name: eq2
form: 2
