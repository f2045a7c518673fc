"""The deep plastic step in plain numpy, written from docs/semantics.md ("Deep plastic policies") and not from the
kernel: the tests hold :mod:`plasticrl.kernels.deep` to it, and ``make bench``'s ``deep`` section times the two side
by side (what a researcher would write without numba: numpy per layer, Eq. 3's ordered sweep a Python loop, since
its recurrent state runs from synapse to synapse).

One trial: ``begin(obs)`` starts an episode and returns the first action, ``step(obs, reward)`` learns from the
transition and returns the next action, ``end(reward_obs..)`` learns from an episode's last transition.
"""

from __future__ import annotations

import numpy as np


def _order(n_feed, n_recur, n_out, major="input", bias="last"):
    cols = list(range(n_feed)) + list(range(n_feed + 1, n_feed + 1 + n_recur))
    cols = cols + [n_feed] if bias == "last" else [n_feed] + cols
    if major == "output":
        return [(j, k) for j in range(n_out) for k in cols]
    return [(j, k) for k in cols for j in range(n_out)]


class DeepReference:
    """A deep plastic policy over ``sizes = [obs_dim, h_1, .., n_actions]`` (its starting weights ``W0``: a list of
    ``[n_out, n_in]`` matrices) under ``form`` 0 (static), 3 (Eq. 3) or 4/5 (ABCD shared / per synapse)."""

    def __init__(self, sizes, W0, genome, form=3, share="all", recurrent=True, box=None, modulated=False,
                 normalise=False, reward_scale=1.0, major="input", bias="last", reset_policy=True):
        self.sizes, self.form, self.share = list(sizes), int(form), share
        self.L = len(sizes) - 1
        self.W = [np.array(w, dtype=np.float64) for w in W0]
        self.g = np.asarray(genome, dtype=np.float64)
        self.recurrent, self.box, self.mod, self.norm = recurrent, box, modulated, normalise
        self.reward_scale, self.reset_policy = float(reward_scale), reset_policy
        A = sizes[-1]
        self.orders = [_order(sizes[l], A if (l == self.L - 1 and recurrent) else 0, sizes[l + 1], major, bias)
                       for l in range(self.L)]
        self.o_prev = np.zeros(A)
        self.offsets = np.cumsum([0] + [w.size for w in self.W])

    def _forward(self, obs):
        x = np.concatenate([np.asarray(obs, dtype=np.float64), [1.0]])
        self.inputs, self.posts = [], []
        for l, W in enumerate(self.W):
            if l == self.L - 1 and self.recurrent:
                x = np.concatenate([x, self.o_prev_in])
            self.inputs.append(x)
            h = np.tanh(W @ x)  # the kernel sums k = 0.. from 0.0; matmul may order the sum otherwise (tests allow ulps)
            self.posts.append(h)
            x = np.concatenate([h, [1.0]])
        out = self.posts[-1]
        if self.box is not None:
            low, high = self.box
            return low + (out + 1.0) * 0.5 * (high - low)
        return int(np.argmax(out))

    def begin(self, obs):
        if self.reset_policy:
            self.o_prev[:] = 0.0
        self.o_prev_in = self.o_prev.copy()
        return self._forward(obs)

    def _learn(self, reward):
        if self.form == 0:
            return
        r = reward / self.reward_scale
        y = 0.0
        for l in range(self.L):
            W, pre, post = self.W[l], self.inputs[l], self.posts[l]
            if self.form == 3:
                w = self.g[6 * l:6 * l + 6] if self.share == "layer" else self.g[:6]
                if self.share == "layer":
                    y = 0.0
                c = w[3] * r + w[4]
                for j, k in self.orders[l]:
                    v = w[0] * pre[k] + w[1] * post[j] + w[2] * W[j, k] + c + w[5] * y
                    y = 8.0 * v / (1.0 + abs(v))
                    W[j, k] += y
            else:
                if self.form == 5:
                    co = self.g[5 * self.offsets[l]:5 * self.offsets[l + 1]].reshape(W.shape[0], W.shape[1], 5)
                    A, B, C, eta, D = (co[..., i] for i in range(5))
                else:
                    w = self.g[5 * l:5 * l + 5] if self.share == "layer" else self.g[:5]
                    A, B, C, eta, D = w
                m = r if self.mod else 1.0
                W += m * eta * (A * np.outer(post, pre) + B * pre[None, :] + C * post[:, None] + D)
            if self.norm:
                mx = np.abs(W).max()
                if mx > 0:
                    W /= mx

    def step(self, obs, reward):
        """Learn from the transition to ``obs`` paying ``reward``, then act on ``obs``."""
        self._learn(reward)
        self.o_prev_in = self.posts[-1].copy()
        return self._forward(obs)

    def end(self, reward):
        """The episode ended with ``reward``: learn from it; the outputs carry to the next episode."""
        self._learn(reward)
        self.o_prev = self.posts[-1].copy()

    def flat(self) -> np.ndarray:
        return np.concatenate([w.reshape(-1) for w in self.W])
