# Eq. 3 as a rule form of one's own (examples/rules/eq3_again.py): the same tables as rule=eq3.
name: eq3_again
form: eq3_again
window: 1
state_reset: step
recurrent_pre: input
update: async
share: all
