"""The learning-rule ANN of Section 2.2, in its three forms, with everything each form needs.

One output neuron ``y = squash(x) = 8x / (1 + |x|)`` with a bias and a self-recurrent connection from
its previous output; ``y`` is added to the queried synapse. Every synapse of the policy is queried once
per step, in a fixed order (``policy.order``, ``policy.bias_position``: :func:`plasticrl.kernels.policy.synapse_order`),
the rule's recurrent state carried from one synapse to the next: the paper's "ordered asynchronous
update". Weight layouts (:func:`rule_input_names` gives the names):

* Eq. 3 (``form=3``, 6 weights, Table 4's order): ``pre_t, post_t, theta_t, r_{t+1}, bias, out``;
* Eq. 2 (``form=2``, 8 weights): ``pre_{t+1}, post_{t+1}, pre_t, post_t, theta_t, r_{t+1}, bias, out``
  where the ``t+1`` activations come from the new observation through the *unmodified* weights
  (:func:`lookahead`);
* Eq. 1 (``form=1``, window ``m``, ``4m + 4`` weights): ``pre_{t+1}, pre_t .. pre_{t-m+1}``,
  ``post_{t+1}, post_t .. post_{t-m+1}``, ``theta_t .. theta_{t-m+1}``, ``r_{t+1} .. r_{t-m+2}``, bias,
  out. Histories (:func:`push_history`) start at zero each episode. With ``m = 1`` it carries exactly
  Eq. 2's inputs, reordered.

The linear Hebbian "ABCD" rules of Najarro & Risi 2020 (issue 22; docs/semantics.md, "ABCD rules"), no
recurrent state, no theta input: ``dw_jk = m * eta * (A pre_k post_j + B pre_k + C post_j + D)`` with
``m = r_{t+1}`` (``rule.modulation=reward``, a three-factor rule) or ``m = 1`` (``none``):

* ``form=4`` (``rule=abcd``, ``rule=abcd_mod``): one set ``A, B, C, eta, D`` shared by all synapses (5 weights,
  HebbianMetaLearning's coefficient order of ``ABCD_lr``);
* ``form=5`` (``rule=abcd_synapse``): one set per synapse, ``5 * n_synapses`` weights, synapse ``j * n_in + k``'s
  set at ``w[5 (j * n_in + k) : 5 (j * n_in + k) + 5]`` (the weights' memory order, not the rule's visiting order).

Every synapse reads the same pre-update ``pre``/``post`` and no weight, so the update is order-free: the sweep is
dense in memory order (:func:`sweep_abcd`) and ``rule.update=sync`` would be the same rule (refused as
meaningless). ``rule.normalise=max_abs`` (the ABCD files' default, Najarro & Risi's per-layer normalisation) divides
every policy weight by the largest ``|W|`` after each step's update (:func:`normalise_max_abs`; any form may use it).

"pre" of a feed-forward synapse is its input value (observation or 1.0); of a recurrent synapse from
output ``k`` it is ``o_{t-1}(k)``, the value that crossed the synapse at step ``t``
(``rule.recurrent_pre=current`` takes ``o_t(k)`` instead: :func:`presynaptic`). "post" is the output
layer's activation ``o_t(j)`` of the synapse's output neuron (``policy.output``).

The rule's recurrent state ``y`` is reset (``rule.state_reset``) before every synapse, at every step
(default), at every episode or once a trial.

Synchronous rules (``rule.update=sync``, Section 5's z^-n; docs/sync.md). Every synapse keeps its own
rule state ``Y[j, k]``: the recurrent input of synapse ``(j, k)`` at step ``t`` is the rule's output for
the same synapse at step ``t - 1`` (a delay of ``n`` internal time steps, ``n`` = the number of synapses),
and every synapse reads the same pre-update values (``theta_t``, pre, post), so the order of the synapses
means nothing and the sweep is a dense, vectorisable loop over ``W`` in memory order (:func:`sync_eq3`,
:func:`sync_eq2`, :func:`sync_eq1`). ``rule.state_reset`` under sync: ``synapse`` = no recurrent
connection (the state is never read; the same rule as ``async`` with ``synapse``), ``episode`` = every
``Y`` set to 0 at each episode start, ``trial`` = 0 once, at the trial's start; ``step`` is refused (the
state is read one step after it is written, so a reset every step would zero it before every read:
that is ``synapse``, and accepting it would make the default ``step`` silently drop the recurrence).
"""

import operator
import warnings
from dataclasses import dataclass

from numba import types
from numba.extending import overload

from plasticrl.errors import require
from plasticrl.kernels.rule_form import RuleFormHandle, RuleFormType, load_rule_form
from plasticrl.kernels.policy import ARGMAX_NAMES, ARGMAX_NET, OUTPUT_NAMES, first_argmax, output_activation, policy_forward
from plasticrl.kernels.simd.generic import fabs, ld, per_step, splat, st, where

RESET_SYNAPSE, RESET_STEP, RESET_EPISODE, RESET_TRIAL = 0, 1, 2, 3
RESET_NAMES = {"synapse": RESET_SYNAPSE, "step": RESET_STEP, "episode": RESET_EPISODE, "trial": RESET_TRIAL}
PRE_INPUT, PRE_CURRENT = 0, 1
PRE_NAMES = {"input": PRE_INPUT, "current": PRE_CURRENT}
UPDATE_ASYNC, UPDATE_SYNC = 0, 1
UPDATE_NAMES = {"async": UPDATE_ASYNC, "sync": UPDATE_SYNC}
#: What each ``rule.state_reset`` means under ``rule.update=sync`` (absent: refused, see the module doc).
SYNC_RESETS = {"synapse": "no recurrent connection", "episode": "every synapse's state 0 at each episode start",
               "trial": "every synapse's state 0 once, at the trial's start"}
ABCD_TANH_WARNING = ("rule=abcd/abcd_mod with policy.output=tanh: every policy weight starts at 1.0 and one coefficient set "
                     "changes every output's row alike, so the rows stay identical forever (every action a coin flip); "
                     "add policy.output=winner (or onehot), or use rule=abcd_synapse")
SYNC_TANH_WARNING = ("rule.update=sync with policy.output=tanh: every policy weight starts at 1.0, so the outputs tie at "
                     "the first step and a synchronous rule keeps the rows identical forever (every action a coin flip); "
                     "add policy.output=onehot (or winner)")


ABCD_NAMES = ["A", "B", "C", "eta", "D"]  # HebbianMetaLearning's ABCD_lr order: eta * (A pre post + B pre + C post + D)
N_ABCD = len(ABCD_NAMES)
MODULATION_NAMES = {"none": 0, "reward": 1}
NORMALISE_NAMES = {"none": 0, "max_abs": 1}
FORMS = (0, 1, 2, 3, 4, 5)  # 0: static (no plasticity: the genome is the policy's weights; the deep path only)
#: the group file of each form (rule=<name>); forms 4/5 also name their modulation
FORM_RULE_NAMES = {0: "static", 1: "eq1", 2: "eq2", 3: "eq3", 4: "abcd or abcd_mod", 5: "abcd_synapse"}


def rule_input_names(form: int, window: int = 1, n_synapses: int | None = None) -> list[str]:
    """Names of the rule's weights, in the order of the weight vector. ``form=5`` needs ``n_synapses``
    (its names are ``s<j * n_in + k>.<coefficient>``); an outside form's (:mod:`plasticrl.kernels.rule_form`) are its
    module's ``WEIGHT_NAMES``."""
    if isinstance(form, RuleFormHandle):
        return form.weight_names
    if form == 4:
        return list(ABCD_NAMES)
    if form == 5:
        if n_synapses is None:
            raise ValueError("rule form 5 (abcd_synapse) has 5 weights per synapse: give n_synapses")
        return [f"s{i}.{c}" for i in range(int(n_synapses)) for c in ABCD_NAMES]
    if form == 0:
        if n_synapses is None:
            raise ValueError("rule form 0 (static) is the policy's weights: give n_synapses")
        return [f"w{i}" for i in range(int(n_synapses))]
    if form == 3:
        return ["pre", "post", "theta", "r", "bias", "out"]
    if form == 2:
        return ["pre_next", "post_next", "pre", "post", "theta", "r", "bias", "out"]
    if form == 1:
        m = int(window)
        lag = lambda v, k: f"{v}_t-{k}" if k else f"{v}_t"  # noqa: E731
        return (
            ["pre_next"] + [lag("pre", k) for k in range(m)]
            + ["post_next"] + [lag("post", k) for k in range(m)]
            + [lag("theta", k) for k in range(m)]
            + ["r_next"] + [lag("r", k) for k in range(m - 1)]
            + ["bias", "out"]
        )
    raise ValueError(f"unknown rule form {form}")


def rule_size(form: int, window: int = 1, n_synapses: int | None = None) -> int:
    return len(rule_input_names(form, window, n_synapses))


@dataclass(frozen=True)
class RuleSettings:
    """The rule form and the readings the paper leaves open, as chosen in ``conf/rule`` and ``policy``. ``form``: a
    built-in form's int, or an outside form's dotted module path (made its :class:`RuleFormHandle` here)."""

    form: object = 3
    window: int = 1
    state_reset: str = "step"  # synapse | step | episode | trial
    recurrent_pre: str = "input"  # input (o_{t-1}) | current (o_t)
    argmax: str = "net"  # net | activation
    order_major: str = "input"  # input | output: the uniform default chosen by the study (docs/semantics.md)
    bias_position: str = "last"  # last | first
    reset_policy_state: bool = True  # o_{t-1} := 0 at each episode start
    output: str = "tanh"  # tanh | winner | onehot: the output layer's activation after the action is chosen
    init_weight: float = 1.0
    update: str = "async"  # async (the paper's ordered asynchronous update) | sync (z^-n: per-synapse state, order-free)
    modulation: str = "none"  # ABCD forms: none (Najarro & Risi) | reward (dw times r_{t+1}: a three-factor rule)
    normalise: str = "none"  # none | max_abs (W / max|W| after every step: Najarro & Risi's; the ABCD files' default)

    def __post_init__(self):
        if isinstance(self.form, str):
            object.__setattr__(self, "form", load_rule_form(self.form))
        if not self.outside:
            require(self.form in FORMS, "rule.form", f"must be 0 (static), 1, 2, 3 (Eq. 1/2/3), 4 (ABCD shared) or 5 (ABCD per synapse), got {self.form!r}")
        require(self.modulation in MODULATION_NAMES, "rule.modulation", f"must be one of {list(MODULATION_NAMES)}, got {self.modulation!r}")
        require(self.normalise in NORMALISE_NAMES, "rule.normalise", f"must be one of {list(NORMALISE_NAMES)}, got {self.normalise!r}")
        if self.outside:  # the ordered asynchronous sweep of one genome (plasticrl.kernels.rule_form)
            name = self.form.name
            require(self.update == "async", "rule.update", f"the rule form {name!r} runs in the ordered asynchronous sweep; "
                                                           f"leave rule.update=async")
            require(self.window == 1, "rule.window", f"the rule form {name!r} has no history window; leave rule.window=1")
            require(self.modulation == "none", "rule.modulation", f"modulation applies to the ABCD forms; the rule form "
                                                                  f"{name!r} takes the reward as its input r")
        else:
            require(self.form >= 4 or self.modulation == "none", "rule.modulation",
                    f"the Eq. 1/2/3 rules take the reward as an input; modulation applies to the ABCD forms (4, 5), got {self.modulation!r}")
            require(self.form < 4 or self.update == "async", "rule.update",
                    "the ABCD rules read no weight and keep no rule state, so every order gives the same update: sync would be "
                    "the same rule; leave rule.update=async")
        require(isinstance(self.window, int) and not isinstance(self.window, bool) and self.window >= 1, "rule.window", f"must be an integer >= 1, got {self.window!r}")
        require(self.state_reset in RESET_NAMES, "rule.state_reset", f"must be one of {list(RESET_NAMES)}, got {self.state_reset!r}")
        require(self.recurrent_pre in PRE_NAMES, "rule.recurrent_pre", f"must be one of {list(PRE_NAMES)}, got {self.recurrent_pre!r}")
        require(self.argmax in ARGMAX_NAMES, "policy.argmax", f"must be one of {list(ARGMAX_NAMES)}, got {self.argmax!r}")
        require(self.order_major in ("output", "input"), "policy.order", f"must be 'output' or 'input', got {self.order_major!r}")
        require(self.bias_position in ("last", "first"), "policy.bias_position", f"must be 'last' or 'first', got {self.bias_position!r}")
        require(self.output in OUTPUT_NAMES, "policy.output", f"must be one of {list(OUTPUT_NAMES)}, got {self.output!r}")
        require(self.update in UPDATE_NAMES, "rule.update", f"must be one of {list(UPDATE_NAMES)}, got {self.update!r}")
        if self.update == "sync":
            require(self.state_reset in SYNC_RESETS, "rule.state_reset",
                    f"{self.state_reset!r} means nothing under rule.update=sync (a synapse's state is read one step after it is "
                    f"written, so a reset every step zeroes it before every read); use synapse (no recurrent connection), "
                    f"episode or trial")
            if self.output == "tanh":
                warnings.warn(SYNC_TANH_WARNING, UserWarning, stacklevel=3)

    @property
    def outside(self) -> bool:
        """Whether the form is a module of one's own (:mod:`plasticrl.kernels.rule_form`)."""
        return isinstance(self.form, RuleFormHandle)

    @property
    def n_weights(self) -> int:
        """The genome's length; form 5's depends on the task (:meth:`size`), so it is refused here."""
        require(self.form != 5, "rule", "abcd_synapse has 5 weights per policy synapse, so its genome's length depends on "
                                        "the task; it runs on one task at a time")
        require(self.form != 0, "rule", "rule=static's genome is the policy's weights, so its length depends on the task")
        return rule_size(self.form, self.window)

    def size(self, n_synapses: int) -> int:
        """The genome's length on a policy of ``n_synapses`` synapses."""
        return rule_size(self.form, self.window, n_synapses)


# Every function below is generic (plasticrl.kernels.simd.generic): ``z`` left out, the arguments are float rows
# (the scalar kernel); with a LaneVec ``z`` they are lane rows ``[rows, L]`` (the lane kernel), the same
# operations in the same order. The policy's weights ``W`` are flat (``W[j * n_in + k]``).


@per_step
def squash(x):
    """The rule's output activation ``8x / (1 + |x|)``, in (-8, 8)."""
    return 8.0 * x / (1.0 + fabs(x))


@per_step
def presynaptic(u, out, d, pre_mode, pre, z=0.0):
    """``pre`` of every input column: ``u`` itself, or with the recurrent inputs replaced by ``out``
    (``PRE_CURRENT``)."""
    for k in range(u.shape[0]):
        st(pre, k, ld(u, k, z))
    if pre_mode == PRE_CURRENT:
        for j in range(out.shape[0]):
            st(pre, d + 1 + j, ld(out, j, z))


@per_step
def lookahead(W, un, d, argmax_mode, output_mode, pre_mode, net_n, out_n, pre_n, z=0.0, mc=0):
    """Eq. 1/2's one-step simulation: the policy on the new input ``un`` through the *unmodified*
    weights; fills ``out_n`` (post_{t+1}) and ``pre_n`` (pre_{t+1})."""
    policy_forward(W, un, net_n, out_n, z, mc)
    output_activation(out_n, first_argmax(net_n if argmax_mode == ARGMAX_NET else out_n, z), output_mode, z)
    presynaptic(un, out_n, d, pre_mode, pre_n, z)


@per_step
def push_history(Hpre, Hpost, Htheta, Hr, rows, cols, pre, post, Wf, r, z=0.0):
    """Eq. 1's moving windows: shift every synapse's history by one and put time ``t`` in front.
    ``Hpre[s * m + l]`` (and ``Hpost``, ``Htheta``) is synapse ``s``'s value at ``t - l``."""
    m = Hr.shape[0]
    n_in = pre.shape[0]
    for s in range(rows.shape[0]):
        base = s * m
        for l in range(m - 1, 0, -1):
            st(Hpre, base + l, ld(Hpre, base + l - 1, z))
            st(Hpost, base + l, ld(Hpost, base + l - 1, z))
            st(Htheta, base + l, ld(Htheta, base + l - 1, z))
        st(Hpre, base, ld(pre, cols[s], z))
        st(Hpost, base, ld(post, rows[s], z))
        st(Htheta, base, ld(Wf, rows[s] * n_in + cols[s], z))
    for l in range(m - 1, 0, -1):
        st(Hr, l, ld(Hr, l - 1, z))
    st(Hr, 0, r)


@per_step
def sweep_eq3(Wf, rows, cols, pre, post, r, w, y, reset_each, z=0.0):
    """Eq. 3 over all synapses in order; returns the rule's recurrent state after the sweep."""
    c = ld(w, 3, z) * r + ld(w, 4, z)
    w0 = ld(w, 0, z)
    w1 = ld(w, 1, z)
    w2 = ld(w, 2, z)
    w5 = ld(w, 5, z)
    zero = splat(0.0, z)
    n_in = pre.shape[0]
    for s in range(rows.shape[0]):
        j = rows[s]
        k = cols[s]
        idx = j * n_in + k
        if reset_each:
            y = zero
        wv = ld(Wf, idx, z)
        y = squash(w0 * ld(pre, k, z) + w1 * ld(post, j, z) + w2 * wv + c + w5 * y)
        st(Wf, idx, wv + y)
    return y


@per_step
def sweep_eq2(Wf, rows, cols, pre_n, post_n, pre, post, r, w, y, reset_each, z=0.0):
    """Eq. 2 over all synapses in order; returns the rule's recurrent state after the sweep."""
    c = ld(w, 5, z) * r + ld(w, 6, z)
    w0 = ld(w, 0, z)
    w1 = ld(w, 1, z)
    w2 = ld(w, 2, z)
    w3 = ld(w, 3, z)
    w4 = ld(w, 4, z)
    w7 = ld(w, 7, z)
    zero = splat(0.0, z)
    n_in = pre.shape[0]
    for s in range(rows.shape[0]):
        j = rows[s]
        k = cols[s]
        idx = j * n_in + k
        if reset_each:
            y = zero
        wv = ld(Wf, idx, z)
        y = squash(w0 * ld(pre_n, k, z) + w1 * ld(post_n, j, z) + w2 * ld(pre, k, z) + w3 * ld(post, j, z) + w4 * wv + c
                   + w7 * y)
        st(Wf, idx, wv + y)
    return y


@per_step
def sweep_eq1(Wf, rows, cols, pre_n, post_n, Hpre, Hpost, Htheta, Hr, w, y, reset_each, z=0.0):
    """Eq. 1 with window ``m = Hr.shape[0]`` over all synapses; histories already hold time ``t``.

    ``Hpre[s * m + l]``, ``Hpost[s * m + l]``, ``Htheta[s * m + l]`` hold synapse ``s``'s values at
    ``t - l``; ``Hr[l]`` the reward ``r_{t+1-l}``. Returns the rule's recurrent state after the sweep.
    """
    m = Hr.shape[0]
    n_in = pre_n.shape[0]
    rterm = splat(0.0, z)
    for l in range(m):
        rterm = rterm + ld(w, 3 * m + 2 + l, z) * ld(Hr, l, z)
    c = rterm + ld(w, 4 * m + 2, z)
    wy = ld(w, 4 * m + 3, z)
    wpn = ld(w, 0, z)
    wqn = ld(w, m + 1, z)
    zero = splat(0.0, z)
    for s in range(rows.shape[0]):
        j = rows[s]
        k = cols[s]
        idx = j * n_in + k
        x = wpn * ld(pre_n, k, z) + wqn * ld(post_n, j, z) + c + wy * (zero if reset_each else y)
        base = s * m
        for l in range(m):
            x = x + (ld(w, 1 + l, z) * ld(Hpre, base + l, z) + ld(w, m + 2 + l, z) * ld(Hpost, base + l, z)
                     + ld(w, 2 * m + 2 + l, z) * ld(Htheta, base + l, z))
        y = squash(x)
        st(Wf, idx, ld(Wf, idx, z) + y)
    return y


@per_step
def sync_eq3(W, Y, pre, post, r, w, recur, z=0.0):
    """Eq. 3, synchronous: every synapse ``W[j, k]`` at once from the same pre-update values.

    ``y[j, k] = squash(w0 pre[k] + w1 post[j] + w2 W[j, k] + w3 r + w4 + w5 Y[j, k])``, then
    ``W[j, k] += y`` and ``Y[j, k] = y`` (its own output, read at the next step). ``recur=False``: no
    recurrent connection (``Y`` is neither read nor written; the term is ``w5 * 0``, as the async sweep's
    with a reset before every synapse). In place is exact: each synapse reads only its own ``theta``.
    ``W``, ``Y`` flat (``[j * n_in + k]``). A dense loop in memory order, no gather, no loop-carried
    dependence: on floats LLVM vectorises the inner loop; on lanes it is vector over trials.
    """
    n_in = pre.shape[0]
    w0 = ld(w, 0, z)
    w1 = ld(w, 1, z)
    w2 = ld(w, 2, z)
    w5 = ld(w, 5, z)
    c = ld(w, 3, z) * r + ld(w, 4, z)
    zt = w5 * 0.0
    for j in range(post.shape[0]):
        p = w1 * ld(post, j, z)
        for k in range(n_in):
            idx = j * n_in + k
            wv = ld(W, idx, z)
            if recur:
                y = squash(w0 * ld(pre, k, z) + p + w2 * wv + c + w5 * ld(Y, idx, z))
                st(Y, idx, y)
            else:
                y = squash(w0 * ld(pre, k, z) + p + w2 * wv + c + zt)
            st(W, idx, wv + y)


@per_step
def sync_eq2(W, Y, pre_n, post_n, pre, post, r, w, recur, z=0.0):
    """Eq. 2, synchronous (see :func:`sync_eq3`); the inputs in Eq. 2's weight order."""
    n_in = pre.shape[0]
    w0 = ld(w, 0, z)
    w1 = ld(w, 1, z)
    w2 = ld(w, 2, z)
    w3 = ld(w, 3, z)
    w4 = ld(w, 4, z)
    w7 = ld(w, 7, z)
    c = ld(w, 5, z) * r + ld(w, 6, z)
    zt = w7 * 0.0
    for j in range(post.shape[0]):
        pn = w1 * ld(post_n, j, z)
        p = w3 * ld(post, j, z)
        for k in range(n_in):
            idx = j * n_in + k
            wv = ld(W, idx, z)
            if recur:
                y = squash(w0 * ld(pre_n, k, z) + pn + w2 * ld(pre, k, z) + p + w4 * wv + c + w7 * ld(Y, idx, z))
                st(Y, idx, y)
            else:
                y = squash(w0 * ld(pre_n, k, z) + pn + w2 * ld(pre, k, z) + p + w4 * wv + c + zt)
            st(W, idx, wv + y)


@per_step
def sync_push_history(Gpre, Gpost, Gtheta, Hr, pre, post, W, r, z=0.0):
    """Eq. 1's moving windows for the synchronous sweep, lag-major: ``Gpre[l * n_in + k]``,
    ``Gpost[l * n_out + j]``, ``Gtheta[l * n_syn + j * n_in + k]`` and ``Hr[l]`` hold time ``t - l``
    (``Hr``: ``r_{t+1-l}``); shifts by one and puts time ``t`` (``theta_t`` = ``W`` before this step's
    update) in front."""
    m = Hr.shape[0]
    n_in = pre.shape[0]
    n_out = post.shape[0]
    n_syn = n_out * n_in
    for l in range(m - 1, 0, -1):
        for k in range(n_in):
            st(Gpre, l * n_in + k, ld(Gpre, (l - 1) * n_in + k, z))
        for j in range(n_out):
            st(Gpost, l * n_out + j, ld(Gpost, (l - 1) * n_out + j, z))
        for s in range(n_syn):
            st(Gtheta, l * n_syn + s, ld(Gtheta, (l - 1) * n_syn + s, z))
        st(Hr, l, ld(Hr, l - 1, z))
    for k in range(n_in):
        st(Gpre, k, ld(pre, k, z))
    for j in range(n_out):
        st(Gpost, j, ld(post, j, z))
    for s in range(n_syn):
        st(Gtheta, s, ld(W, s, z))
    st(Hr, 0, r)


@per_step
def sync_eq1(W, Y, X, pre_n, post_n, Gpre, Gpost, Gtheta, Hr, w, recur, z=0.0):
    """Eq. 1 with window ``m = Hr.shape[0]``, synchronous (see :func:`sync_eq3`); histories
    (:func:`sync_push_history`) already hold time ``t``. ``X[n_in]`` is scratch: one row of net inputs,
    built lag by lag so that every inner loop runs over ``k`` (contiguous)."""
    m = Hr.shape[0]
    n_in = pre_n.shape[0]
    n_out = post_n.shape[0]
    n_syn = n_out * n_in
    rterm = splat(0.0, z)
    for l in range(m):
        rterm = rterm + ld(w, 3 * m + 2 + l, z) * ld(Hr, l, z)
    c = rterm + ld(w, 4 * m + 2, z)
    wy = ld(w, 4 * m + 3, z)
    w0 = ld(w, 0, z)
    wpn = ld(w, m + 1, z)
    zt = wy * 0.0
    for j in range(n_out):
        pn = wpn * ld(post_n, j, z)
        for k in range(n_in):
            if recur:
                st(X, k, w0 * ld(pre_n, k, z) + pn + c + wy * ld(Y, j * n_in + k, z))
            else:
                st(X, k, w0 * ld(pre_n, k, z) + pn + c + zt)
        for l in range(m):
            a = ld(w, 1 + l, z)
            b = ld(w, m + 2 + l, z) * ld(Gpost, l * n_out + j, z)
            g = ld(w, 2 * m + 2 + l, z)
            for k in range(n_in):
                st(X, k, ld(X, k, z) + (a * ld(Gpre, l * n_in + k, z) + b + g * ld(Gtheta, l * n_syn + j * n_in + k, z)))
        for k in range(n_in):
            idx = j * n_in + k
            y = squash(ld(X, k, z))
            if recur:
                st(Y, idx, y)
            st(W, idx, ld(W, idx, z) + y)


@per_step
def sweep_abcd(W, pre, post, r, w, per_synapse, modulated, z=0.0):
    """The ABCD rules (forms 4/5) on every synapse, in memory order:
    ``W[j, k] += (m * eta) * (((A * pre[k]) * post[j] + B * pre[k]) + C * post[j] + D)``, ``m = r`` when
    ``modulated`` else 1; the coefficients shared (``w[0:5]``) or synapse ``j * n_in + k``'s
    (``w[5 (j n_in + k) : ...]``). Reads no weight: in place is exact and the order means nothing."""
    n_in = pre.shape[0]
    g = r if modulated else splat(1.0, z)
    a = ld(w, 0, z)
    b = ld(w, 1, z)
    c = ld(w, 2, z)
    e = g * ld(w, 3, z)
    dd = ld(w, 4, z)
    for j in range(post.shape[0]):
        q = ld(post, j, z)
        for k in range(n_in):
            idx = j * n_in + k
            if per_synapse:
                base = idx * 5
                a = ld(w, base, z)
                b = ld(w, base + 1, z)
                c = ld(w, base + 2, z)
                e = g * ld(w, base + 3, z)
                dd = ld(w, base + 4, z)
            p = ld(pre, k, z)
            st(W, idx, ld(W, idx, z) + e * (a * p * q + b * p + c * q + dd))


@per_step
def normalise_max_abs(W, z=0.0):
    """``W /= max |W|`` (Najarro & Risi's per-layer normalisation; our policy is one layer). An all-zero ``W``
    (nothing to scale; their division would make NaN) is left as it is."""
    mx = splat(0.0, z)
    for s in range(W.shape[0]):
        v = fabs(ld(W, s, z))
        mx = where(v > mx, v, mx)
    mx = where(mx > 0.0, mx, splat(1.0, z))
    for s in range(W.shape[0]):
        st(W, s, ld(W, s, z) / mx)


def _rule_step(form=None, update=None):
    """The rule's step for one ``rule.form`` and ``rule.update`` known when the kernel is compiled, or, with
    ``None``, read at run time (a caller whose switches are not constants)."""
    known = form is not None and update is not None
    known_sync = update == UPDATE_SYNC

    def rule_update(FORM, UPDATE, RECUR, EACH, ARGMAX, OUTPUT, PRE, W, Y, rows, cols, un, d, pre, out, nxt, hist, sync_hist,
                    r, w, y, mod, norm, z=0.0, mc=0):
        """One step of the rule on every synapse, after the action: Eq. 1/2's look-ahead, then the ordered
        sweep (``UPDATE`` async; returns the rule's state ``y`` after it) or the synchronous one (``Y``), or the
        ABCD sweep (forms 4/5; ``mod``: reward-modulated); then, with ``norm``, :func:`normalise_max_abs`. The
        scalar kernel, the lane kernel and the agent-step kernel all call this; ``pre`` (:func:`presynaptic`) is
        already filled. Scratch rows come in three tuples: ``nxt = (pre_n, net_n, out_n)`` (Eq. 1/2's
        look-ahead), ``hist = (Hpre, Hpost, Htheta, Hr)`` (Eq. 1's windows, :func:`push_history`) and
        ``sync_hist = (Gpre, Gpost, Gtheta, X)`` (synchronous Eq. 1, :func:`sync_push_history`).

        In a kernel where ``FORM`` and ``UPDATE`` are compile-time constants (the scalar, lane and agent-step
        kernels' closures) numba builds this body for that form alone, every other branch pruned before it is
        typed, and inlines it; elsewhere it branches at run time. Python 3.11 passes more than 30 positional
        arguments as ``*args``, which numba cannot inline: hence the tuples.
        """
        F = form if known else FORM
        SYNC = known_sync if known else UPDATE == UPDATE_SYNC
        if F >= 4:
            sweep_abcd(W, pre, out, r, w, F == 5, mod, z)
        else:
            pre_n, net_n, out_n = nxt
            if F != 3:
                lookahead(W, un, d, ARGMAX, OUTPUT, PRE, net_n, out_n, pre_n, z, mc)
            if SYNC:
                if F == 3:
                    sync_eq3(W, Y, pre, out, r, w, RECUR, z)
                elif F == 2:
                    sync_eq2(W, Y, pre_n, out_n, pre, out, r, w, RECUR, z)
                else:
                    Gpre, Gpost, Gtheta, X = sync_hist
                    sync_push_history(Gpre, Gpost, Gtheta, hist[3], pre, out, W, r, z)
                    sync_eq1(W, Y, X, pre_n, out_n, Gpre, Gpost, Gtheta, hist[3], w, RECUR, z)
            elif F == 3:
                y = sweep_eq3(W, rows, cols, pre, out, r, w, y, EACH, z)
            elif F == 2:
                y = sweep_eq2(W, rows, cols, pre_n, out_n, pre, out, r, w, y, EACH, z)
            else:
                Hpre, Hpost, Htheta, Hr = hist
                push_history(Hpre, Hpost, Htheta, Hr, rows, cols, pre, out, W, r, z)
                y = sweep_eq1(W, rows, cols, pre_n, out_n, Hpre, Hpost, Htheta, Hr, w, y, EACH, z)
        if norm:
            normalise_max_abs(W, z)
        return y

    return rule_update


rule_update = _rule_step()


@overload(rule_update, prefer_literal=True, inline="always")
def _rule_update(FORM, UPDATE, RECUR, EACH, ARGMAX, OUTPUT, PRE, W, Y, rows, cols, un, d, pre, out, nxt, hist, sync_hist, r, w,
                 y, mod, norm, z=0.0, mc=0):
    if isinstance(FORM, RuleFormType):
        return _outside_step(FORM.module.synapse)
    lit = lambda t: t.literal_value if isinstance(t, types.IntegerLiteral) else None  # noqa: E731
    return _rule_step(lit(FORM), lit(UPDATE))


def _outside_step(synapse):
    """``rule_update`` for an outside form: the ordered sweep of :func:`sweep_eq3`, each synapse's change the
    module's ``synapse`` (:mod:`plasticrl.kernels.rule_form`), then the normalisation."""

    def rule_update(FORM, UPDATE, RECUR, EACH, ARGMAX, OUTPUT, PRE, W, Y, rows, cols, un, d, pre, out, nxt, hist, sync_hist,
                    r, w, y, mod, norm, z=0.0, mc=0):
        zero = splat(0.0, z)
        n_in = pre.shape[0]
        for s in range(rows.shape[0]):
            j = rows[s]
            k = cols[s]
            idx = j * n_in + k
            if EACH:
                y = zero
            wv = ld(W, idx, z)
            y = synapse(ld(pre, k, z), ld(out, j, z), wv, r, w, y, z)
            st(W, idx, wv + y)
        if norm:
            normalise_max_abs(W, z)
        return y

    return rule_update


@overload(operator.eq)
def _form_is(a, b):
    """``FORM == 1`` in a kernel whose form is an outside one: never (its branches are the built-in forms')."""
    if isinstance(a, RuleFormType) and isinstance(b, types.Integer):
        return lambda a, b: False
