"""The learning-rule ANN of Section 2.2, in its three forms, with everything each form needs.

One output neuron ``y = squash(x) = 8x / (1 + |x|)`` with a bias and a self-recurrent connection from
its previous output; ``y`` is added to the queried synapse. Every synapse of the policy is queried once
per step, in a fixed order (``policy.order``, ``policy.bias_position``: :func:`plasticrl.policy.synapse_order`),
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

"pre" of a feed-forward synapse is its input value (observation or 1.0); of a recurrent synapse from
output ``k`` it is ``o_{t-1}(k)``, the value that crossed the synapse at step ``t``
(``rule.recurrent_pre=current`` takes ``o_t(k)`` instead: :func:`presynaptic`). "post" is the output
layer's activation ``o_t(j)`` of the synapse's output neuron (``policy.output``).

The rule's recurrent state ``y`` is reset (``rule.state_reset``) before every synapse, at every step
(default), at every episode or once a trial.
"""

from dataclasses import dataclass

from numba import njit

from .errors import require
from .policy import ARGMAX_NAMES, ARGMAX_NET, OUTPUT_NAMES, first_argmax, output_activation, policy_forward

RESET_SYNAPSE, RESET_STEP, RESET_EPISODE, RESET_TRIAL = 0, 1, 2, 3
RESET_NAMES = {"synapse": RESET_SYNAPSE, "step": RESET_STEP, "episode": RESET_EPISODE, "trial": RESET_TRIAL}
PRE_INPUT, PRE_CURRENT = 0, 1
PRE_NAMES = {"input": PRE_INPUT, "current": PRE_CURRENT}


def rule_input_names(form: int, window: int = 1) -> list[str]:
    """Names of the rule's weights, in the order of the weight vector."""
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


def rule_size(form: int, window: int = 1) -> int:
    return len(rule_input_names(form, window))


@dataclass(frozen=True)
class RuleSettings:
    """The rule form and the readings the paper leaves open, as chosen in ``conf/rule`` and ``policy``."""

    form: int = 3
    window: int = 1
    state_reset: str = "step"  # synapse | step | episode | trial
    recurrent_pre: str = "input"  # input (o_{t-1}) | current (o_t)
    argmax: str = "net"  # net | activation
    order_major: str = "output"  # output | input
    bias_position: str = "last"  # last | first
    reset_policy_state: bool = True  # o_{t-1} := 0 at each episode start
    output: str = "tanh"  # tanh | winner | onehot: the output layer's activation after the action is chosen
    init_weight: float = 1.0

    def __post_init__(self):
        require(self.form in (1, 2, 3), "rule.form", f"must be 1, 2 or 3 (Eq. 1/2/3), got {self.form!r}")
        require(isinstance(self.window, int) and not isinstance(self.window, bool) and self.window >= 1, "rule.window", f"must be an integer >= 1, got {self.window!r}")
        require(self.state_reset in RESET_NAMES, "rule.state_reset", f"must be one of {list(RESET_NAMES)}, got {self.state_reset!r}")
        require(self.recurrent_pre in PRE_NAMES, "rule.recurrent_pre", f"must be one of {list(PRE_NAMES)}, got {self.recurrent_pre!r}")
        require(self.argmax in ARGMAX_NAMES, "policy.argmax", f"must be one of {list(ARGMAX_NAMES)}, got {self.argmax!r}")
        require(self.order_major in ("output", "input"), "policy.order", f"must be 'output' or 'input', got {self.order_major!r}")
        require(self.bias_position in ("last", "first"), "policy.bias_position", f"must be 'last' or 'first', got {self.bias_position!r}")
        require(self.output in OUTPUT_NAMES, "policy.output", f"must be one of {list(OUTPUT_NAMES)}, got {self.output!r}")

    @property
    def n_weights(self) -> int:
        return rule_size(self.form, self.window)


@njit(cache=True, error_model="numpy")
def squash(x):
    """The rule's output activation ``8x / (1 + |x|)``, in (-8, 8)."""
    return 8.0 * x / (1.0 + abs(x))


@njit(cache=True, error_model="numpy")
def presynaptic(u, out, d, pre_mode, pre):
    """``pre`` of every input column: ``u`` itself, or with the recurrent inputs replaced by ``out``
    (``PRE_CURRENT``)."""
    for k in range(u.shape[0]):
        pre[k] = u[k]
    if pre_mode == PRE_CURRENT:
        for j in range(out.shape[0]):
            pre[d + 1 + j] = out[j]


@njit(cache=True, error_model="numpy")
def lookahead(W, un, d, argmax_mode, output_mode, pre_mode, net_n, out_n, pre_n):
    """Eq. 1/2's one-step simulation: the policy on the new input ``un`` through the *unmodified*
    weights; fills ``out_n`` (post_{t+1}) and ``pre_n`` (pre_{t+1})."""
    policy_forward(W, un, net_n, out_n)
    output_activation(out_n, first_argmax(net_n if argmax_mode == ARGMAX_NET else out_n), output_mode)
    presynaptic(un, out_n, d, pre_mode, pre_n)


@njit(cache=True, error_model="numpy")
def push_history(Hpre, Hpost, Htheta, Hr, rows, cols, pre, post, Wf, r):
    """Eq. 1's moving windows: shift every synapse's history by one and put time ``t`` in front."""
    m = Hr.shape[0]
    n_in = pre.shape[0]
    for s in range(rows.shape[0]):
        for l in range(m - 1, 0, -1):
            Hpre[s, l] = Hpre[s, l - 1]
            Hpost[s, l] = Hpost[s, l - 1]
            Htheta[s, l] = Htheta[s, l - 1]
        Hpre[s, 0] = pre[cols[s]]
        Hpost[s, 0] = post[rows[s]]
        Htheta[s, 0] = Wf[rows[s] * n_in + cols[s]]
    for l in range(m - 1, 0, -1):
        Hr[l] = Hr[l - 1]
    Hr[0] = r


@njit(cache=True, error_model="numpy")
def sweep_eq3(Wf, rows, cols, pre, post, r, w, y, reset_each):
    """Eq. 3 over all synapses in order; returns the rule's recurrent state after the sweep."""
    w0, w1, w2, w3, w4, w5 = w[0], w[1], w[2], w[3], w[4], w[5]
    c = w3 * r + w4
    n_in = pre.shape[0]
    for s in range(rows.shape[0]):
        j = rows[s]
        k = cols[s]
        idx = j * n_in + k
        if reset_each:
            y = 0.0
        y = squash(w0 * pre[k] + w1 * post[j] + w2 * Wf[idx] + c + w5 * y)
        Wf[idx] += y
    return y


@njit(cache=True, error_model="numpy")
def sweep_eq2(Wf, rows, cols, pre_n, post_n, pre, post, r, w, y, reset_each):
    """Eq. 2 over all synapses in order; returns the rule's recurrent state after the sweep."""
    c = w[5] * r + w[6]
    n_in = pre.shape[0]
    for s in range(rows.shape[0]):
        j = rows[s]
        k = cols[s]
        idx = j * n_in + k
        if reset_each:
            y = 0.0
        y = squash(w[0] * pre_n[k] + w[1] * post_n[j] + w[2] * pre[k] + w[3] * post[j] + w[4] * Wf[idx] + c + w[7] * y)
        Wf[idx] += y
    return y


@njit(cache=True, error_model="numpy")
def sweep_eq1(Wf, rows, cols, pre_n, post_n, Hpre, Hpost, Htheta, Hr, w, y, reset_each):
    """Eq. 1 with window ``m = Hr.shape[0]`` over all synapses; histories already hold time ``t``.

    ``Hpre[s, l]``, ``Hpost[s, l]``, ``Htheta[s, l]`` hold synapse ``s``'s values at ``t - l``;
    ``Hr[l]`` the reward ``r_{t+1-l}``. Returns the rule's recurrent state after the sweep.
    """
    m = Hr.shape[0]
    n_in = pre_n.shape[0]
    rterm = 0.0
    for l in range(m):
        rterm += w[3 * m + 2 + l] * Hr[l]
    c = rterm + w[4 * m + 2]
    wy = w[4 * m + 3]
    for s in range(rows.shape[0]):
        j = rows[s]
        k = cols[s]
        x = w[0] * pre_n[k] + w[m + 1] * post_n[j] + c + wy * (0.0 if reset_each else y)
        for l in range(m):
            x += w[1 + l] * Hpre[s, l] + w[m + 2 + l] * Hpost[s, l] + w[2 * m + 2 + l] * Htheta[s, l]
        y = squash(x)
        Wf[j * n_in + k] += y
    return y
