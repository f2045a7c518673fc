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

from plasticrl.kernels.rng import randint
from plasticrl.kernels.simd.generic import ld, per_step, splat, st, tanh, where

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
    return layer_order(obs_dim, n_out, n_out, major, bias)


def layer_order(n_feed: int, n_recur: int, n_out: int, major: str = "output", bias: str = "last") -> np.ndarray:
    """:func:`synapse_order` of any layer (:mod:`plasticrl.kernels.deep`): ``n_in = n_feed + 1 + n_recur`` columns
    (feed, bias, recurrent), ``n_out`` rows; the paper's layer has ``n_recur = n_out``."""
    n_in = n_feed + 1 + n_recur
    cols = list(range(n_feed)) + list(range(n_feed + 1, n_in))
    cols = cols + [n_feed] if bias == "last" else [n_feed] + cols
    if major == "output":
        order = [j * n_in + k for j in range(n_out) for k in cols]
    else:
        order = [j * n_in + k for k in cols for j in range(n_out)]
    return np.asarray(order, dtype=np.int64)


@per_step
def policy_forward(W, u, net, out, z=0.0, mc=0):
    """``net = W @ u`` (from 0.0, column by column), ``out = tanh(net)``; ``W`` flat, ``W[j * n_in + k]``.
    Generic (:mod:`plasticrl.kernels.simd.generic`): float rows, or lane rows with ``z``/``mc``."""
    n_in = u.shape[0]
    for j in range(net.shape[0]):
        s = splat(0.0, z)
        for k in range(n_in):
            s = s + ld(W, j * n_in + k, z) * ld(u, k, z)
        st(net, j, s)
        st(out, j, tanh(s, mc))


@per_step
def best_first(v, z=0.0):
    """The largest value of ``v``, how many entries share it (a float) and the first index holding it
    (a float). Generic."""
    best = ld(v, 0, z)
    n_best = splat(1.0, z)
    for j in range(1, v.shape[0]):
        vj = ld(v, j, z)
        gt = vj > best
        eq = vj == best
        best = where(gt, vj, best)
        n_best = where(gt, 1.0, where(eq, n_best + 1.0, n_best))
    first = splat(0.0, z)
    for j in range(v.shape[0] - 1, -1, -1):
        first = where(ld(v, j, z) == best, float(j), first)
    return best, n_best, first


@njit(cache=True, error_model="numpy")
def nth_best(v, best, pick):
    """Index of the ``pick``-th entry (from 0, in index order) of ``v`` equal to ``best`` (one trial's
    tie-break: the scalar kernel's, and each tied lane's)."""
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
    best, n_best, first = best_first(v)
    if n_best == 1.0:
        return int(first)
    return nth_best(v, best, randint(rng, int(n_best)))


@njit(cache=True, error_model="numpy")
def select_action(net, out, argmax_mode, rng):
    """Argmax over ``net`` (``ARGMAX_NET``) or ``out`` with a uniformly random tie-break."""
    return argmax_tiebreak(net if argmax_mode == ARGMAX_NET else out, rng)


@per_step
def first_argmax(v, z=0.0):
    """Index (a float) of the first largest value, no draw: the look-ahead activations of Eq. 1/2. Generic."""
    bv = ld(v, 0, z)
    bi = splat(0.0, z)
    for j in range(1, v.shape[0]):
        vj = ld(v, j, z)
        gt = vj > bv
        bi = where(gt, float(j), bi)
        bv = where(gt, vj, bv)
    return bi


@per_step
def output_activation(out, action, output_mode, z=0.0):
    """Overwrite ``out`` (the tanh activations) with the output layer's activation after choosing
    ``action`` (an index, or a lane vector of them). Generic."""
    if output_mode == OUTPUT_TANH:
        return
    for j in range(out.shape[0]):
        won = action == float(j)
        if output_mode == OUTPUT_ONEHOT:
            st(out, j, where(won, 1.0, 0.0))
        else:
            st(out, j, where(won, ld(out, j, z), 0.0))


@per_step
def act(W, u, net, out, argmax_mode, output_mode, script, n_script, rng, log, n_tie, t_trial, mc=0):
    """One action of one trial (the fused trial kernel and the agent-step kernel): the forward pass, the
    argmax over the net input (``ARGMAX_NET``) or the activation, a tie broken by :func:`tie_pick` as the
    trial's ``n_tie``-th, then the output layer. Returns ``(action, ties met so far)``."""
    policy_forward(W, u, net, out, 0.0, mc)
    v = net if argmax_mode == ARGMAX_NET else out
    best, n_best, first = best_first(v)
    if n_best == 1.0:
        a = int(first)
    else:
        a = nth_best(v, best, tie_pick(script, n_script, rng, log, n_tie, t_trial, int(n_best)))
        n_tie += 1
    output_activation(out, a, output_mode)
    return a, n_tie


@njit(cache=True, error_model="numpy")
def tie_pick(script, n_script, rng, log, q, t_trial, n_best):
    """The choice at a trial's ``q``-th tie among ``n_best`` outputs: ``script[q]`` while the script
    lasts, else a draw from the trial's stream; logged as ``log[q] = (t_trial, n_best, choice)`` while
    the log has room. The scalar kernel and each tied lane of the lane kernel call this."""
    pick = script[q] if q < n_script else randint(rng, n_best)
    if q < log.shape[0]:
        log[q, 0] = t_trial
        log[q, 1] = n_best
        log[q, 2] = pick
    return pick
