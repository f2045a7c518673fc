# The linear Hebbian "ABCD" rule of Najarro & Risi 2020 (HebbianMetaLearning's ABCD_lr), one coefficient set for
# every synapse -> 5 weights (A, B, C, eta, D): dw_jk = eta * (A pre_k post_j + B pre_k + C post_j + D), no reward.
# Choices and their sources: docs/semantics.md, "ABCD rules". No rule state and no theta input: state_reset and
# update mean nothing here (update=sync is refused: it would be the same rule).
defaults: [eq3]
name: abcd
form: 4
modulation: none             # none (Najarro & Risi) | reward (rule=abcd_mod)
normalise: max_abs           # W / max|W| after every step (HebbianMetaLearning, non-Bullet envs) | none
