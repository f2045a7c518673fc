"""A plastic policy of any depth, with discrete or continuous actions: the deep step kernel (issue 35).

The paper's policy is one layer: ``u = [obs_t, 1, o_{t-1}]``, ``o_t = tanh(W u)``. With hidden layers
``policy.hidden = [h_1, .., h_H]`` the policy is ``L = H + 1`` layers, each a weight matrix over its input
``[feed, 1, recur]`` (docs/semantics.md, "Deep plastic policies"):

* layer 0 feeds on the observation, a hidden layer ``l`` on layer ``l - 1``'s tanh activations, and every
  layer has its own bias unit (the last of the feed columns' neighbours, as in the paper's layout);
* the output layer keeps the paper's full recurrence (``policy.recurrent=true``): its input ends with the
  previous outputs ``o_{t-1}``. So ``hidden=[]`` is exactly the paper's policy, column for column;
  ``policy.recurrent=false`` drops those columns (HebbianMetaLearning's feed-forward net);
* every synapse of every layer is plastic: at step ``t + 1`` the rule sees, for synapse ``(j, k)`` of layer
  ``l``, ``pre`` = the layer's input ``k`` at ``t`` (for a recurrent column ``o_{t-1}(k)``, or ``o_t(k)``
  under ``rule.recurrent_pre=current``), ``post`` = the layer's activation ``j`` at ``t``, its weight and
  ``r_{t+1}``. Layers are swept from the input's to the output's, each in ``policy.order``; Eq. 3's recurrent
  state ``y`` runs on from one layer to the next when the rule is shared (``rule.share=all``);
* ``rule.share``: ``all`` (one rule for every synapse, the paper's), ``layer`` (layer ``l`` has its own
  weights, ``w[n l : n (l + 1)]``, and its own ``y``) or ``synapse`` (the ABCD coefficients per synapse,
  ``rule=abcd_synapse``: synapse ``s`` of the flat weight vector at ``w[5 s : 5 s + 5]``);
* ``rule=static`` (form 0): no plasticity; the genome is the policy's weights themselves, the control the
  field uses;
* actions: Discrete takes the argmax of the output layer's net input with the fused kernel's tie-break and
  output readings (:func:`plasticrl.kernels.policy.act`); a Box maps each tanh output ``o`` in (-1, 1) onto its
  bounds, ``a = low + (o + 1) (high - low) / 2``.

The rule's equations are :mod:`plasticrl.kernels.rule`'s own sweeps (``sweep_eq3``, ``sweep_abcd``,
``normalise_max_abs``, per layer), called on each layer's slice of the flat weight vector: no equation is
written twice. ``hidden=[]`` on a Discrete env makes the same operations in the same order as the agent-step
kernel (:mod:`plasticrl.gym.agent`): tests/test_deep.py holds the two equal, and the deep kernel to a plain
numpy step (:mod:`plasticrl.oracle.deep`) on random nets.
"""

from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from plasticrl.kernels.envs.core import observe
from plasticrl.kernels.policy import act, layer_order, policy_forward
from plasticrl.kernels.rule import RESET_EPISODE, RESET_STEP, RESET_SYNAPSE, normalise_max_abs, presynaptic, sweep_abcd, sweep_eq3

FORM_STATIC = 0
SHARE_ALL, SHARE_LAYER, SHARE_SYNAPSE = 0, 1, 2
SHARE_NAMES = {"all": SHARE_ALL, "layer": SHARE_LAYER, "synapse": SHARE_SYNAPSE}
#: the forms the deep kernel runs: static, Eq. 3, ABCD shared, ABCD per synapse (Eq. 1/2's look-ahead is one layer's)
DEEP_FORMS = (0, 3, 4, 5)
N_FORM = {3: 6, 4: 5}  # a shared rule's weights
#: columns of a layout row: inputs, outputs, feed columns (before the bias), weight offset, input offset, output offset
N_IN, N_OUT, N_FEED, W_OFF, X_OFF, H_OFF = range(6)


class Layout(NamedTuple):
    """The layers of a deep policy as plain arrays (what the kernel reads)."""

    lay: np.ndarray  # int64 [L, 6]: N_IN, N_OUT, N_FEED, W_OFF, X_OFF, H_OFF
    rows: np.ndarray  # int64: each layer's visiting order, row (output) index within the layer
    cols: np.ndarray  # int64: column (input) index within the layer
    s_off: np.ndarray  # int64 [L + 1]: layer l's synapses are rows[s_off[l]:s_off[l + 1]]
    n_weights: int  # synapses in all
    n_x: int  # the layers' inputs, end to end
    n_h: int  # the layers' outputs, end to end

    @property
    def n_layers(self) -> int:
        return int(self.lay.shape[0])

    def shapes(self) -> list[tuple[int, int]]:
        """``(n_out, n_in)`` of every layer."""
        return [(int(r[N_OUT]), int(r[N_IN])) for r in self.lay]


def make_layout(obs_dim: int, n_actions: int, hidden=(), recurrent: bool = True, major: str = "input",
                bias: str = "last") -> Layout:
    """The :class:`Layout` of a policy over ``obs_dim`` observed components with ``n_actions`` outputs."""
    sizes = [int(obs_dim)] + [int(h) for h in hidden] + [int(n_actions)]
    L = len(sizes) - 1
    lay = np.zeros((L, 6), dtype=np.int64)
    rows, cols, s_off = [], [], [0]
    w_off = x_off = h_off = 0
    for l in range(L):
        n_feed, n_out = sizes[l], sizes[l + 1]
        n_recur = n_actions if (l == L - 1 and recurrent) else 0
        n_in = n_feed + 1 + n_recur
        lay[l] = (n_in, n_out, n_feed, w_off, x_off, h_off)
        order = layer_order(n_feed, n_recur, n_out, major, bias)
        rows.append(order // n_in)
        cols.append(order % n_in)
        s_off.append(s_off[-1] + order.shape[0])
        w_off, x_off, h_off = w_off + n_in * n_out, x_off + n_in, h_off + n_out
    cat = lambda parts: np.ascontiguousarray(np.concatenate(parts).astype(np.int64))  # noqa: E731
    return Layout(lay, cat(rows), cat(cols), np.asarray(s_off, dtype=np.int64), w_off, x_off, h_off)


def genome_size(form: int, share: str, layout: Layout) -> int:
    """The rule's weight vector on this policy: static, the policy's weights; ABCD per synapse, 5 a synapse;
    a shared rule's weights once (``all``) or once a layer (``layer``)."""
    if form == FORM_STATIC:
        return layout.n_weights
    if form == 5:
        return 5 * layout.n_weights
    return N_FORM[form] * (layout.n_layers if share == "layer" else 1)


class DeepState(NamedTuple):
    """Every per-trial quantity of a batch of ``J`` trials (one row a trial)."""

    W: np.ndarray  # float64 [J, n_weights]: every layer's weights, flat, layer after layer
    X: np.ndarray  # [J, n_x]: every layer's input at t
    N: np.ndarray  # [J, n_h]: net inputs at t
    H: np.ndarray  # [J, n_h]: activations at t (the last layer's: after the output reading)
    pre: np.ndarray  # [J, n_in of the output layer]: its pre-synaptic values
    o_prev: np.ndarray  # [J, n_actions]
    y: np.ndarray  # [J, L]: the rule's recurrent state (share=all: column 0)
    rng: np.ndarray  # uint64 [J, 1]: each trial's tie-break stream
    n_tie: np.ndarray  # int64 [J]
    t_trial: np.ndarray  # int64 [J]


def new_deep_state(W0: np.ndarray, layout: Layout, n_actions: int, streams) -> DeepState:
    """A fresh batch starting from the weights ``W0 [J, n_weights]``, every state zero."""
    J = W0.shape[0]
    z = lambda *shape: np.zeros((J,) + shape)  # noqa: E731
    return DeepState(np.ascontiguousarray(W0, dtype=np.float64).copy(), z(layout.n_x), z(layout.n_h), z(layout.n_h),
                     z(int(layout.lay[-1, N_IN])), z(n_actions), z(layout.n_layers),
                     np.asarray(streams, dtype=np.uint64).reshape(J, 1).copy(), np.zeros(J, dtype=np.int64),
                     np.zeros(J, dtype=np.int64))


@lru_cache(maxsize=None)
def deep_kernel(form: int, share: int, box: bool, argmax: int, output: int, pre_mode: int, rule_reset: int,
                modulated: bool = False, normalise: bool = False):
    """The deep step kernel for one combination of switches (compile-time constants; compiled once, cached).

    ``kernel(lay, rows, cols, s_off, reset_policy, obs_idx, obs_center, obs_half, reward_scale, W_rules, job_row, S,
    live, obs, reward, learn, ended, begin, obs_start, scripts, n_scripts, logs, low, high, actions, box_actions)``
    advances each trial ``j = live[q]`` by one step as :func:`plasticrl.gym.agent.agent_kernel` does (learn from
    the transition to ``obs[j]`` paying ``reward[j]``; an episode ending; a new one beginning at ``obs_start[j]``;
    then the next action: ``actions[j]`` for Discrete, ``box_actions[j]`` for a Box, -1 / untouched when the trial
    ended its last episode). ``W_rules[job_row[j]]`` is trial ``j``'s genome."""
    FORM, SHARE, BOX, ARGMAX, OUTPUT, PRE, RESET = form, share, bool(box), argmax, output, pre_mode, rule_reset
    MOD, NORM = bool(modulated), bool(normalise)
    EACH = RESET == RESET_SYNAPSE
    NR = N_FORM.get(form, 5)

    @njit(cache=True, error_model="numpy")
    def step_all(lay, rows, cols, s_off, reset_policy, obs_idx, obs_center, obs_half, reward_scale, W_rules, job_row, S,
                 live, obs, reward, learn, ended, begin, obs_start, scripts, n_scripts, logs, low, high, actions,
                 box_actions):
        L = lay.shape[0]
        last = L - 1
        d = obs_idx.shape[0]
        A = S.o_prev.shape[1]
        ni_o, no_o, nf_o, wo_o, xo_o, ho_o = lay[last, 0], lay[last, 1], lay[last, 2], lay[last, 3], lay[last, 4], lay[last, 5]
        n_rec = ni_o - nf_o - 1  # the output layer's recurrent columns (A, or 0)
        for q in range(live.shape[0]):
            j = live[q]
            W, X, N, H, o_prev, ys = S.W[j], S.X[j], S.N[j], S.H[j], S.o_prev[j], S.y[j]
            out = H[ho_o:ho_o + no_o]
            if learn[j]:
                if FORM != FORM_STATIC:
                    rs = reward[j] / reward_scale
                    g = W_rules[job_row[j]]
                    y = 0.0 if RESET == RESET_STEP else ys[0]
                    for l in range(L):
                        ni, no, nf, wo, xo, ho = lay[l, 0], lay[l, 1], lay[l, 2], lay[l, 3], lay[l, 4], lay[l, 5]
                        Wl = W[wo:wo + ni * no]
                        post = H[ho:ho + no]
                        if l == last:
                            presynaptic(X[xo:xo + ni], post, nf, PRE, S.pre[j])
                            pre = S.pre[j]
                        else:
                            pre = X[xo:xo + ni]
                        base = NR * l if SHARE == SHARE_LAYER else 0
                        if FORM == 3:
                            if SHARE == SHARE_LAYER:
                                y = 0.0 if RESET == RESET_STEP else ys[l]
                            y = sweep_eq3(Wl, rows[s_off[l]:s_off[l + 1]], cols[s_off[l]:s_off[l + 1]], pre, post, rs,
                                          g[base:base + 6], y, EACH)
                            if SHARE == SHARE_LAYER:
                                ys[l] = y
                        elif FORM == 4:
                            sweep_abcd(Wl, pre, post, rs, g[base:base + 5], False, MOD)
                        else:
                            sweep_abcd(Wl, pre, post, rs, g[5 * wo:5 * (wo + ni * no)], True, MOD)
                        if NORM:
                            normalise_max_abs(Wl)
                    if SHARE != SHARE_LAYER:
                        ys[0] = y
                if not ended[j]:
                    observe(obs[j], obs_idx, obs_center, obs_half, X)
                    X[d] = 1.0
                    for k in range(n_rec):
                        X[xo_o + nf_o + 1 + k] = out[k]
            if ended[j]:
                for k in range(A):
                    o_prev[k] = out[k]
            if begin[j]:
                if reset_policy:
                    o_prev[:] = 0.0
                if RESET == RESET_EPISODE:
                    ys[:] = 0.0
                observe(obs_start[j], obs_idx, obs_center, obs_half, X)
                X[d] = 1.0
                for k in range(n_rec):
                    X[xo_o + nf_o + 1 + k] = o_prev[k]
            elif ended[j]:
                actions[j] = -1  # the trial's last episode ended: no action
                continue
            for l in range(last):  # the hidden layers, then the output layer
                ni, no, nf, wo, xo, ho = lay[l, 0], lay[l, 1], lay[l, 2], lay[l, 3], lay[l, 4], lay[l, 5]
                policy_forward(W[wo:wo + ni * no], X[xo:xo + ni], N[ho:ho + no], H[ho:ho + no], 0.0, 0)
                xn = lay[l + 1, 4]
                for k in range(no):
                    X[xn + k] = H[ho + k]
                X[xn + no] = 1.0
            Wo, uo, net = W[wo_o:wo_o + ni_o * no_o], X[xo_o:xo_o + ni_o], N[ho_o:ho_o + no_o]
            if BOX:
                policy_forward(Wo, uo, net, out, 0.0, 0)
                for k in range(A):
                    box_actions[j, k] = low[k] + (out[k] + 1.0) * 0.5 * (high[k] - low[k])
                actions[j] = 0
            else:
                a, n_tie = act(Wo, uo, net, out, ARGMAX, OUTPUT, scripts[j], n_scripts[j], S.rng[j], logs[j], S.n_tie[j],
                               S.t_trial[j])
                S.n_tie[j] = n_tie
                actions[j] = a
            S.t_trial[j] += 1

    return step_all
