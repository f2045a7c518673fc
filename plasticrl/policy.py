"""The policy ANN (Section 2.1): no hidden layer, fully recurrent tanh outputs, weights start at 1.0.

Inputs are the observation (``d`` values), a bias unit and the previous activations of the ``n``
outputs (full recurrence, self-connections included). The weight matrix ``W[n, d + 1 + n]`` has its
columns in the order ``[obs_0 .. obs_{d-1}, bias, out_0 .. out_{n-1}]``; the input vector ``u`` of a
step is ``[obs_t, 1, o_{t-1}]``. ``net = W u``, ``o_t = tanh(net)``. The action is the argmax of
``net`` (``policy.argmax=net``, default) or of ``o_t``, ties broken uniformly at random from the
trial's stream (:func:`argmax_tiebreak`, which SARSA's greedy choice uses too).

Output layer (``policy.output``). By default every output keeps its tanh activation. The paper selects
the action of "the neuron with the highest activation" without saying what the other neurons carry
afterwards; ``winner`` reads the layer as winner-take-all (the winner keeps ``tanh(net)``, the others
0) and ``onehot`` as the action's code (1 at the winner, 0 elsewhere). Either replaces ``o_t`` after
the action is chosen: the rule's "post", and what the recurrent synapses carry at ``t + 1``. The
look-ahead activations of Eq. 1/2 (no action is taken from them) name the first largest output the
winner, without a draw (:func:`first_argmax`), so the trial's random stream is the same for every
rule form.
"""

import numpy as np
from numba import njit

from .rng import randint

ARGMAX_NET, ARGMAX_ACTIVATION = 0, 1
ARGMAX_NAMES = {"net": ARGMAX_NET, "activation": ARGMAX_ACTIVATION}
OUTPUT_TANH, OUTPUT_WINNER, OUTPUT_ONEHOT = 0, 1, 2
OUTPUT_NAMES = {"tanh": OUTPUT_TANH, "winner": OUTPUT_WINNER, "onehot": OUTPUT_ONEHOT}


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
def best_count(v):
    """The largest value of ``v`` and how many entries share it."""
    best = v[0]
    n_best = 1
    for j in range(1, v.shape[0]):
        if v[j] > best:
            best = v[j]
            n_best = 1
        elif v[j] == best:
            n_best += 1
    return best, n_best


@njit(cache=True, error_model="numpy")
def nth_best(v, best, pick):
    """Index of the ``pick``-th entry (from 0, in index order) of ``v`` equal to ``best``."""
    for j in range(v.shape[0]):
        if v[j] == best:
            if pick == 0:
                return j
            pick -= 1
    return 0


@njit(cache=True, error_model="numpy")
def argmax_tiebreak(v, rng):
    """Index of the largest value of ``v``; a tie among ``k`` values draws one uniformly from ``rng``
    (one draw, only when ``k > 1``)."""
    best, n_best = best_count(v)
    return nth_best(v, best, 0 if n_best == 1 else randint(rng, n_best))


@njit(cache=True, error_model="numpy")
def select_action(net, out, argmax_mode, rng):
    """Argmax over ``net`` (``ARGMAX_NET``) or ``out`` with a uniformly random tie-break."""
    return argmax_tiebreak(net if argmax_mode == ARGMAX_NET else out, rng)


@njit(cache=True, error_model="numpy")
def first_argmax(v):
    """Index of the first largest value (no draw: the look-ahead activations of Eq. 1/2)."""
    best = 0
    for j in range(1, v.shape[0]):
        if v[j] > v[best]:
            best = j
    return best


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
