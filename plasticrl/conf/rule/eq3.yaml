# Eq. 3 (the paper's form): inputs pre_t, post_t, theta_t, r_{t+1}, bias, recurrent out -> 6 weights.
name: eq3
form: 3
window: 1
state_reset: step            # rule's recurrent state reset each time step, carried across that step's synapses
recurrent_pre: input         # pre of a recurrent synapse: o_{t-1} (input) | o_t (current)
update: async                # async: the paper's ordered asynchronous update (one rule state carried synapse to synapse)
                             # sync: z^-n, each synapse its own state, order-free (docs/sync.md; state_reset synapse|episode|trial)
share: all                   # all: one rule for every synapse (the paper) | layer: one per layer of a deep policy (task=gym)
