# ABCD with one coefficient set (A, B, C, eta, D) per policy synapse -> 5 x n_synapses weights (Najarro & Risi's
# per-synapse rule), reward-modulated like abcd_mod (issue 22; rule.modulation=none is their exact, unmodulated one).
# Synapse j * n_in + k's set is weights[5 (j n_in + k) : 5 (j n_in + k) + 5]. One task at a time (the genome's
# length is the task's synapse count times 5).
defaults: [abcd]
name: abcd_synapse
form: 5
modulation: reward
share: synapse               # one coefficient set per synapse
