# No plasticity: the genome is the policy's weights themselves, evolved directly (the field's control, issue 35).
# Runs on task=gym (the deep kernel); its length is the policy's synapse count.
name: static
form: 0
window: 1
state_reset: step
recurrent_pre: input
update: async
share: all
