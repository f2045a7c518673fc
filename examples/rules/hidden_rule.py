"""A learning-rule ANN with a hidden layer: Section 2.2's rule (inputs pre, post, theta, r; one self-recurrent
output 8x / (1 + |x|)) with two softsign hidden units between the inputs and the output, a nonlinear rule of the
kind the paper's Section 5 points to. 14 weights:

    h_i = s(a_i . (pre, post, theta, r) + b_i),  s(v) = v / (1 + |v|),  i = 1, 2
    y'  = squash(c_1 h_1 + c_2 h_2 + bias + out * y)

softsign rather than tanh: it is the generic vocabulary's ``fabs`` alone, so the lane kernel's numbers equal the
scalar kernel's on every machine (plasticrl.kernels.simd.generic).
"""

from plasticrl.kernels.rule import squash
from plasticrl.kernels.simd.generic import fabs, ld, per_step

INPUTS = ("pre", "post", "theta", "r")
WEIGHT_NAMES = tuple(f"h{i}.{v}" for i in (1, 2) for v in INPUTS + ("bias",)) + ("c1", "c2", "bias", "out")


@per_step
def softsign(v):
    return v / (1.0 + fabs(v))


@per_step
def synapse(pre, post, theta, r, w, y, z=0.0):
    h1 = softsign(ld(w, 0, z) * pre + ld(w, 1, z) * post + ld(w, 2, z) * theta + ld(w, 3, z) * r + ld(w, 4, z))
    h2 = softsign(ld(w, 5, z) * pre + ld(w, 6, z) * post + ld(w, 7, z) * theta + ld(w, 8, z) * r + ld(w, 9, z))
    return squash(ld(w, 10, z) * h1 + ld(w, 11, z) * h2 + ld(w, 12, z) + ld(w, 13, z) * y)
