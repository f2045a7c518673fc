"""Eq. 3 written as a rule form of one's own (plasticrl.kernels.rule_form): the smallest one, and the check that
the plumbing is exact (tests/test_extending.py: it gives rule=eq3's tables to the bit)."""

from plasticrl.kernels.rule import squash
from plasticrl.kernels.simd.generic import ld, per_step

WEIGHT_NAMES = ("pre", "post", "theta", "r", "bias", "out")  # Table 4's order, as rule=eq3's


@per_step
def synapse(pre, post, theta, r, w, y, z=0.0):
    # the same operations in the same order as plasticrl.kernels.rule.sweep_eq3
    c = ld(w, 3, z) * r + ld(w, 4, z)
    return squash(ld(w, 0, z) * pre + ld(w, 1, z) * post + ld(w, 2, z) * theta + c + ld(w, 5, z) * y)
