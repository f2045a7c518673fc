"""Plain-Python SARSA(lambda) with tile coding, written apart from the numba kernels (none is called).

It exists for two reasons: tests check the kernels against it (tile indices, and whole trials
return for return, since the arithmetic is done in the same order), and the benchmark measures the
kernels' speed-up over it. Everything is a literal transcription: :func:`tiles` of Sutton's C
``GetTiles``/``hash_UNH``, :class:`SplitMix64` of the project's stream, :class:`ReferenceSarsa` of
the update described in :mod:`plasticrl.sarsa.agent` (traces in a dict, weights in a dict).
The environment is the engine's (``env_reset``/``env_step``, called from Python), so that the
reference agent sees exactly the states the kernel sees.
"""

import math

_MASK = (1 << 64) - 1
_GOLDEN = 0x9E3779B97F4A7C15
_M1 = 0xBF58476D1CE4E5B9
_M2 = 0x94D049BB133111EB


def _mix64(z):
    z = ((z ^ (z >> 30)) * _M1) & _MASK
    z = ((z ^ (z >> 27)) * _M2) & _MASK
    return z ^ (z >> 31)


class SplitMix64:
    """The project's SplitMix64 stream (:mod:`plasticrl.kernels.rng`) in Python integers."""

    def __init__(self, state):
        self.state = int(state) & _MASK

    @staticmethod
    def stream_seed(seed, a, b):
        z = _mix64((int(seed) + _GOLDEN) & _MASK)
        z = _mix64(z ^ ((int(a) * _M1 + _GOLDEN) & _MASK))
        return _mix64(z ^ ((int(b) * _M2 + _GOLDEN) & _MASK))

    def next_u64(self):
        self.state = (self.state + _GOLDEN) & _MASK
        return _mix64(self.state)

    def uniform(self):
        return (self.next_u64() >> 11) * (1.0 / 9007199254740992.0)

    def randint(self, n):
        k = int(self.uniform() * n)
        return k if k < n else n - 1


def rndseq(seed=None):
    """Sutton's 2048 random unsigned 32-bit numbers, from the fixed seed of :mod:`.tiles`."""
    if seed is None:
        seed = 0x5EED_711E5
    g = SplitMix64(seed)
    return [g.next_u64() & 0xFFFFFFFF for _ in range(2048)]


_RNDSEQ = rndseq()


def hash_unh(coordinates, memory, table=None, increment=449):
    """Sutton's ``hash_UNH``."""
    table = _RNDSEQ if table is None else table
    total = 0
    for i, c in enumerate(coordinates):
        total += table[(c + increment * i) % 2048]
    return total % memory


def tile_coordinates(floats, ints, num_tilings):
    """The ``num_tilings`` coordinate vectors (tuples) that Sutton's ``GetTiles`` hashes: each names one tile."""
    qstate = [int(math.floor(x * num_tilings)) for x in floats]
    base = [0] * len(floats)
    out = []
    for j in range(num_tilings):
        coordinates = []
        for i in range(len(floats)):
            coordinates.append(qstate[i] - (qstate[i] - base[i]) % num_tilings)
            base[i] += 1 + 2 * i
        coordinates.append(j)
        coordinates.extend(int(v) for v in ints)
        out.append(tuple(coordinates))
    return out


def tiles(floats, ints, num_tilings, memory, table=None):
    """Sutton's ``GetTiles``: the ``num_tilings`` tile indices of the scaled ``floats`` and ``ints``."""
    return [hash_unh(c, memory, table) for c in tile_coordinates(floats, ints, num_tilings)]


class ReferenceSarsa:
    """SARSA(lambda), one trial's learner; ``begin`` at an episode's start, then ``step`` per transition."""

    def __init__(self, n_actions, alpha, gamma, lambda_, epsilon, tilings, intervals, window,
                 window_action=True, traces="accumulating", memory=10**6, min_trace=0.01, rng=None, q_init=0.0,
                 index="hashed"):
        self.n_actions = n_actions
        self.step_size = alpha / tilings
        self.gamma, self.lam, self.epsilon = gamma, lambda_, epsilon
        self.tilings, self.intervals = tilings, intervals
        self.window, self.window_action = window, window_action
        self.replacing = traces == "replacing"
        self.memory, self.min_trace = memory, min_trace
        self.exact = index == "exact"  # a weight per coordinate tuple (the dict is the collision-free table)
        self.rng = rng
        self.w0 = q_init / tilings  # every weight starts here (stored lazily: absent key = w0)
        self.w = {}
        self.e = {}

    def _floats(self, obs, prev_obs, prev_action):
        fl = [(o + 1.0) * 0.5 * self.intervals for o in obs]
        if self.window == 1:
            fl += [(o + 1.0) * 0.5 * self.intervals for o in prev_obs]
            if self.window_action:
                fl.append(prev_action * self.n_actions / (self.n_actions - 1.0))
        return fl

    def _features(self, obs, prev_obs, prev_action):
        fl = self._floats(obs, prev_obs, prev_action)
        if self.exact:
            return [tile_coordinates(fl, [a], self.tilings) for a in range(self.n_actions)]
        return [tiles(fl, [a], self.tilings, self.memory) for a in range(self.n_actions)]

    def _q(self, feats):
        s = 0.0
        for f in feats:
            s += self.w.get(f, self.w0)
        return s

    def _policy(self, q):
        if self.epsilon > 0.0 and self.rng.uniform() < self.epsilon:
            return self.rng.randint(self.n_actions)
        best = max(q)
        tied = [a for a in range(self.n_actions) if q[a] == best]
        return tied[0] if len(tied) == 1 else tied[self.rng.randint(len(tied))]

    def begin(self, obs):
        self.e = {}
        self.obs = list(obs)
        self.F = self._features(self.obs, self.obs, 0.5 * (self.n_actions - 1))
        self.a = self._policy([self._q(f) for f in self.F])
        return self.a

    def step(self, r, obs, terminal):
        """Learn from ``(s, a, r, s')``; returns ``a'`` (None at a terminal state)."""
        prev, a = self.obs, self.a
        self.obs = list(obs)
        for f in list(self.e):
            v = self.e[f] * (self.gamma * self.lam)
            if v < self.min_trace:
                del self.e[f]
            else:
                self.e[f] = v
        if self.replacing:
            for b in range(self.n_actions):
                if b != a:
                    for f in self.F[b]:
                        self.e.pop(f, None)
        for f in self.F[a]:
            self.e[f] = 1.0 if self.replacing else self.e.get(f, 0.0) + 1.0
        delta = r - self._q(self.F[a])
        a_next = None
        if not terminal:
            F_next = self._features(self.obs, prev, float(a))
            q_next = [self._q(f) for f in F_next]
            a_next = self._policy(q_next)
            delta += self.gamma * q_next[a_next]
            self.F, self.a = F_next, a_next
        s = self.step_size * delta
        for f, v in self.e.items():
            self.w[f] = self.w.get(f, self.w0) + s * v
        return a_next


def _observe(state, task):
    return [(float(state[i]) - float(task.obs_center[i])) / float(task.obs_half[i]) for i in task.obs_idx]


def reference_run_trial(task, settings, n_episodes, seed, trial=0, memory=10**6, max_total_steps=None):
    """One trial of :class:`ReferenceSarsa` on ``task``: ``(returns, steps)`` lists, like one row of
    :func:`plasticrl.sarsa.run_sarsa` (same stream ``stream_seed(seed, 0, trial)``).
    ``max_total_steps`` stops early (for the benchmark)."""
    import numpy as np

    from plasticrl.kernels.envs.core import MAX_STATE, env_reset, env_step

    s = dict(settings)
    agent = ReferenceSarsa(task.n_actions, s["alpha"], s["gamma"], s["lambda_"], s["epsilon"], s["tilings"],
                           s["intervals"], s["window"], s.get("window_action", True),
                           s.get("traces", "accumulating"), memory=memory, q_init=float(s.get("q_init") or 0.0),
                           index=s.get("index") or "hashed",
                           rng=SplitMix64(SplitMix64.stream_seed(seed, 0, trial)))
    state = np.zeros(MAX_STATE)
    returns, steps = [], []
    total_steps = 0
    for ep in range(n_episodes):
        params = task.levels[(ep // task.block) % task.levels.shape[0]]
        env_reset(task.family_id, state, params)
        a = agent.begin(_observe(state, task))
        total, t = 0.0, 0
        while True:
            r, done = env_step(task.family_id, state, a, params)
            total += r
            t += 1
            total_steps += 1
            a = agent.step(r, _observe(state, task), done)
            if done or t >= task.max_steps or (max_total_steps is not None and total_steps >= max_total_steps):
                break
        returns.append(total)
        steps.append(t)
        if max_total_steps is not None and total_steps >= max_total_steps:
            break
    return returns, steps
