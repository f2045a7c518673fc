# ABCD (rule=abcd), multiplied by the scaled reward r_{t+1}: a reward-modulated three-factor rule, 5 weights.
defaults: [abcd]
name: abcd_mod
modulation: reward
