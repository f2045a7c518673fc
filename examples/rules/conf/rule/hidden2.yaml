# A rule form of one's own (examples/rules/hidden_rule.py): the learning-rule ANN with two hidden units, 14 weights.
# plasticrl --config-dir examples/rules/conf rule=hidden2 task=mountain_car
name: hidden2
form: hidden_rule            # the module's dotted path: found on PYTHONPATH or beside the --config-dir
window: 1
state_reset: step            # as rule=eq3: the recurrent state reset each time step, carried across its synapses
recurrent_pre: input
update: async                # an outside form runs in the ordered asynchronous sweep
share: all
