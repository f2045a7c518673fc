"""The serial limit: a minimal numba loop of mountain car's online trial (partial observability, Eq. 3,
the default reading) written as one plain function, with nothing the engine's generality adds.

It does the same work as the engine's kernel for that reading (``policy.order=output``,
``bias_position=last``, ``argmax=net``, ``output=tanh``, ``state_reset=step``): the physics, the policy
over ``[x, 1, o_{t-1}]``, the tie-break, and Eq. 3 over the 15 synapses with the rule's state carried
from synapse to synapse. ``benchmarks/trial.py`` times it beside the kernel in the same run, and checks
that both give the same returns, so the figure is of the same work.
"""

import math

import numpy as np
from numba import njit

from plasticrl.kernels.rng import randint


@njit(cache=True, error_model="numpy")
def minimal_mountain_car(w, n_episodes, seed, returns, steps):
    n_out, n_in = 3, 5  # [x, bias, o_0, o_1, o_2]
    W = np.full((n_out, n_in), 1.0)
    cols = np.array([0, 2, 3, 4, 1])  # observation, recurrent inputs, bias last
    u = np.zeros(n_in)
    net = np.zeros(n_out)
    out = np.zeros(n_out)
    rng = np.empty(1, dtype=np.uint64)
    rng[0] = seed
    for ep in range(n_episodes):
        x, v = -math.pi / 6, 0.0
        u[2] = u[3] = u[4] = 0.0
        total = 0.0
        t = 0
        while True:
            u[0] = (x + 0.3) / 0.9
            u[1] = 1.0
            best, n_best = -np.inf, 0
            for j in range(n_out):
                s = 0.0
                for k in range(n_in):
                    s += W[j, k] * u[k]
                net[j] = s
                out[j] = math.tanh(s)
                if s > best:
                    best, n_best = s, 1
                elif s == best:
                    n_best += 1
            pick = 0 if n_best == 1 else randint(rng, n_best)
            a = 0
            for j in range(n_out):
                if net[j] == best:
                    if pick == 0:
                        a = j
                        break
                    pick -= 1
            v += (a - 1.0) * 0.001 - 0.0025 * math.cos(3.0 * x)
            v = min(max(v, -0.07), 0.07)
            x = min(max(x + v, -1.2), 0.6)
            if x == -1.2 and v < 0.0:
                v = 0.0
            goal = x > 0.5
            r = 0.0 if goal else -1.0
            total += r
            t += 1
            c = w[3] * r + w[4]
            y = 0.0
            for j in range(n_out):
                for q in range(n_in):
                    k = cols[q]
                    y = w[0] * u[k] + w[1] * out[j] + w[2] * W[j, k] + c + w[5] * y
                    y = 8.0 * y / (1.0 + abs(y))
                    W[j, k] += y
            if goal or t >= 1000:
                break
            for j in range(n_out):
                u[2 + j] = out[j]
        returns[ep] = total
        steps[ep] = t
    return 0
