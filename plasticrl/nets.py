"""The policy ANN (Section 2.1) and the learning-rule ANN in its three forms (Section 2.2).

Policy. Inputs are the observation (``d`` values), a bias unit and the previous activations of the
``n`` outputs (full recurrence, self-connections included). The weight matrix ``W[n, d + 1 + n]`` has
its columns in the order ``[obs_0 .. obs_{d-1}, bias, out_0 .. out_{n-1}]``; the input vector ``u`` of
a step is ``[obs_t, 1, o_{t-1}]``. ``net = W u``, ``o_t = tanh(net)``. The action is the argmax of
``net`` (default) or of ``o_t``, ties broken uniformly at random from the trial's stream.

Rule. One output neuron ``y = 8x / (1 + |x|)`` with a bias and a self-recurrent connection from its
previous output; ``y`` is added to the queried synapse. Every synapse of the policy is queried once per
step, in a fixed order, the rule's recurrent state carried from one synapse to the next (the ordered
asynchronous update). Rule weight layouts (``rule_input_names`` gives the names):

* Eq. 3 (``form=3``, 6 weights, Table 4's order): ``pre_t, post_t, theta_t, r_{t+1}, bias, out``;
* Eq. 2 (``form=2``, 8 weights): ``pre_{t+1}, post_{t+1}, pre_t, post_t, theta_t, r_{t+1}, bias, out``
  where the ``t+1`` activations come from the new observation through the *unmodified* weights;
* Eq. 1 (``form=1``, window ``m``, ``4m + 4`` weights): ``pre_{t+1}, pre_t .. pre_{t-m+1}``,
  ``post_{t+1}, post_t .. post_{t-m+1}``, ``theta_t .. theta_{t-m+1}``, ``r_{t+1} .. r_{t-m+2}``, bias, out.
  Histories start at zero each episode. With ``m = 1`` it carries exactly Eq. 2's inputs, reordered.

"pre" of a feed-forward synapse is its input value (observation or 1.0); of a recurrent synapse from
output ``k`` it is ``o_{t-1}(k)``, the value that crossed the synapse at step ``t`` (``pre_mode=1``
takes ``o_t(k)`` instead). "post" is the tanh activation ``o_t(j)`` of the synapse's output neuron.

Output layer (``output_mode``, ``policy.output``). By default every output keeps its tanh activation. The
paper selects the action of "the neuron with the highest activation" without saying what the other neurons
carry afterwards; ``OUTPUT_WINNER`` reads the layer as winner-take-all (the winner keeps ``tanh(net)``, the
others 0) and ``OUTPUT_ONEHOT`` as the action's code (1 at the winner, 0 elsewhere). Either replaces ``o_t``
after the action is chosen: the rule's "post", and what the recurrent synapses carry at ``t + 1``. The
look-ahead activations of Eq. 1/2 (no action is taken from them) name the first largest output the
winner, without a draw, so the trial's random stream is the same for every rule form.
"""

import numpy as np
from numba import njit

from .rng import randint

# rule recurrent-state reset: before every synapse, every step (default), every episode, once a trial
RESET_SYNAPSE, RESET_STEP, RESET_EPISODE, RESET_TRIAL = 0, 1, 2, 3
RESET_NAMES = {"synapse": RESET_SYNAPSE, "step": RESET_STEP, "episode": RESET_EPISODE, "trial": RESET_TRIAL}
ARGMAX_NET, ARGMAX_ACTIVATION = 0, 1
# the output layer's activation after the action is chosen (what the rule sees as "post" and what the
# recurrent synapses carry): tanh of every output (default) | the winner's tanh, 0 elsewhere | 1 at the
# winner, 0 elsewhere
OUTPUT_TANH, OUTPUT_WINNER, OUTPUT_ONEHOT = 0, 1, 2
OUTPUT_NAMES = {"tanh": OUTPUT_TANH, "winner": OUTPUT_WINNER, "onehot": OUTPUT_ONEHOT}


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


def synapse_order(obs_dim: int, n_out: int, major: str = "output", bias: str = "last") -> np.ndarray:
    """Flat indices ``j * n_in + k`` of the policy's synapses in the order the rule visits them.

    ``major="output"``: all synapses into output 0, then output 1, ...; ``"input"``: all synapses out
    of input 0, then input 1, .... Within that, observations, then recurrent inputs; the bias synapse
    ``bias="last"`` (default) or ``"first"``.
    """
    n_in = obs_dim + 1 + n_out
    cols = list(range(obs_dim)) + list(range(obs_dim + 1, n_in))
    cols = cols + [obs_dim] if bias == "last" else [obs_dim] + cols
    if major == "output":
        order = [j * n_in + k for j in range(n_out) for k in cols]
    else:
        order = [j * n_in + k for k in cols for j in range(n_out)]
    return np.asarray(order, dtype=np.int64)


@njit(cache=True, error_model="numpy")
def policy_forward(W, u, net, out):
    """``net = W @ u``, ``out = tanh(net)``."""
    n_out, n_in = W.shape
    for j in range(n_out):
        s = 0.0
        for k in range(n_in):
            s += W[j, k] * u[k]
        net[j] = s
        out[j] = np.tanh(s)


@njit(cache=True, error_model="numpy")
def select_action(net, out, argmax_mode, rng):
    """Argmax over ``net`` (or ``out``) with a uniformly random tie-break."""
    v = net if argmax_mode == ARGMAX_NET else out
    best = v[0]
    n_best = 1
    for j in range(1, v.shape[0]):
        if v[j] > best:
            best = v[j]
            n_best = 1
        elif v[j] == best:
            n_best += 1
    pick = 0 if n_best == 1 else randint(rng, n_best)
    for j in range(v.shape[0]):
        if v[j] == best:
            if pick == 0:
                return j
            pick -= 1
    return 0


@njit(cache=True, error_model="numpy")
def output_activation(out, action, output_mode):
    """Overwrite ``out`` (the tanh activations) with the output layer's activation after choosing ``action``."""
    if output_mode == OUTPUT_TANH:
        return
    for j in range(out.shape[0]):
        if j != action:
            out[j] = 0.0
        elif output_mode == OUTPUT_ONEHOT:
            out[j] = 1.0


@njit(cache=True, error_model="numpy")
def first_argmax(v):
    """Index of the first largest value (no tie-break draw: used for the look-ahead activations of Eq. 1/2)."""
    best = 0
    for j in range(1, v.shape[0]):
        if v[j] > v[best]:
            best = j
    return best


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
        x = w0 * pre[k] + w1 * post[j] + w2 * Wf[idx] + c + w5 * y
        y = 8.0 * x / (1.0 + abs(x))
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
        x = w[0] * pre_n[k] + w[1] * post_n[j] + w[2] * pre[k] + w[3] * post[j] + w[4] * Wf[idx] + c + w[7] * y
        y = 8.0 * x / (1.0 + abs(x))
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
        y = 8.0 * x / (1.0 + abs(x))
        Wf[j * n_in + k] += y
    return y
