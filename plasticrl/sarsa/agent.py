"""SARSA(lambda) with hashed tile coding and accumulating traces (Sections 3.2 and 3.5, Table 3).

Ported in spirit from Sutton's mountain-car demo (the paper's footnote 1), with the paper's changes.

Features. For a state ``s`` and action ``a`` the active features are the ``nT`` tiles of
:func:`tiles.tiles_per_action`: the floats are the observation scaled so that ``nD`` intervals span
each variable's range, ``x = (obs + 1) / 2 * nD`` (observations are in [-1, 1] over the stated
range), and the action is the one integer of the hash, as in Sutton's code. With a delay window
``w = 1`` the floats are ``[obs_t, obs_{t-1}]`` and, when ``window_action``, ``a_{t-1}`` as a
continuous variable on ``[0, n-1]`` cut into ``n`` intervals (Section 3.5): ``x = a * n / (n - 1)``.
At an episode's first step ``obs_{t-1} := obs_0`` and ``a_{t-1} := (n-1)/2`` (the middle of the
action range: no throttle/torque for three actions).

Values. ``Q(s, a) = sum_j W[F_j(s, a)]``, one weight per tile, ``memory`` (10^6) weights shared by
all actions (the action is hashed in). ``W = q_init / nT`` at the start of a trial, i.e. ``Q = q_init``
(setting ``q_init``, default 0): the paper's optimistic initial value ``r_max / (1 - gamma) = 0`` for the
tasks whose rewards are <= 0. For cart pole's +1 per step that value is unbounded and 0 is the most
*pessimistic* start (the greedy policy then barely explores); see ``docs/semantics.md``. Weights carry over across the episodes of a trial; traces are cleared at
each episode start.

Step size convention: each weight moves by ``(alpha / nT) * delta * e``, i.e. ``alpha`` is the step of
``Q`` itself when all ``nT`` features are new, as in Sutton's code (``alpha / NUM_TILINGS``).

Update, per step (Sutton's loop order): take ``a`` in ``s``, see ``r, s'``; decay all traces by
``gamma * lambda`` (done at the end of the previous step's weight pass, the same arithmetic);
``e_f += 1`` for each active feature of ``(s, a)`` (accumulating traces; a feature
hashed twice counts twice); ``delta = r - Q(s, a)``; if ``s'`` is not terminal choose ``a'``
epsilon-greedily on ``Q(s', .)`` and add ``gamma * Q(s', a')``; ``W_f += (alpha/nT) * delta * e_f`` for
every traced feature. Terminal states have value 0 (the target is ``r``). The step cap (``max_steps``)
is a truncation, not a terminal: the last update bootstraps from ``Q(s', a')`` like every other
non-terminal step, as Sutton's loop does (the cart pole's 100k cap is a success, not a failure).

Traces are a sparse list (Sutton's ``nonzero_traces``): a trace that decays below ``min_trace``
(0.01) is dropped; with ``gamma*lambda < 1`` the list holds at most about
``nT * log(0.01)/log(gamma*lambda)`` entries (1800 for nT = 20, lambda = 0.95). If it ever reaches
``trace_cap`` (10,000) the threshold grows by 10% and the smaller traces are culled (Sutton's
``IncreaseMinTrace``). Rewards are the environment's raw rewards (no scaling).

``traces: replacing`` (not in Table 3; default ``accumulating``, the paper's statement) switches to
Sutton's demo: ``e_f = 1`` for the active features and the other actions' traces of ``s`` cleared.
``index: exact`` (not in the paper) replaces Sutton's hashing (``hash_UNH`` sums table entries, so
distinct tiles can share a slot however large ``memory`` is) by a collision-free table: each tile's
coordinate vector takes its own slot (:func:`.tiles.tiles_per_action_exact`). Measured
(docs/results/sarsa_index/summary.csv; 30 trials x 1000 episodes, mean of the last 200 +- the standard
error over trials, mountain car full state, seeds 0 / 1): accumulating hashed -123.5 / -122.8,
accumulating exact -115.2 / -121.9, replacing hashed -105.7 / -107.3, replacing exact -103.4 / -103.6
(+-0.34): the paper's -103.6 needs replacing traces and no collisions; the paper states accumulating.
With replacing traces the median trial settles (every later return within 2% of its last-200 mean) at episode 102.5-130.5.

Memory per trial: ``memory`` float64 weights (8 MB) and an int32 feature -> trace-slot map (4 MB);
with ``index: exact`` also the table of tile coordinates (``memory`` x (2d + 3) int64).

Actions: epsilon-greedy; with probability ``epsilon`` a uniform action, else the argmax of ``Q``
with ties broken uniformly at random. All draws come from the trial's SplitMix64 stream
``stream_seed(seed, 0, trial)``; no uniform is drawn when ``epsilon = 0`` and no tie-break draw when
the argmax is unique, so results are identical whatever the number of threads.
"""

from dataclasses import dataclass
from typing import Mapping, NamedTuple

import numpy as np
from numba import njit, prange

from plasticrl.kernels.envs import Task
from plasticrl.kernels.envs.core import MAX_STATE, env_observe, env_reset, env_step
from plasticrl.errors import ConfigError, require
from plasticrl.kernels.policy import argmax_tiebreak
from plasticrl.kernels.rng import next_u64, randint, stream_seed
from plasticrl.sarsa.tiles import tiles_per_action_exact, RNDSEQ, tiles_per_action

MIN_TRACE = 0.01
TRACE_CAP = 10_000
DEFAULT_MEMORY = 10**6

# --------------------------------------------------------------------------- sparse traces


@njit(cache=True)
def traces_clear(tr_f, pos, tr_n):
    """Drop every trace."""
    for k in range(tr_n[0]):
        pos[tr_f[k]] = -1
    tr_n[0] = 0


@njit(cache=True)
def _trace_remove(tr_f, tr_e, pos, tr_n, loc):
    pos[tr_f[loc]] = -1
    last = tr_n[0] - 1
    if loc != last:
        g = tr_f[last]
        tr_f[loc] = g
        tr_e[loc] = tr_e[last]
        pos[g] = loc
    tr_n[0] = last


@njit(cache=True)
def _trace_cull(tr_f, tr_e, pos, tr_n, tr_min):
    for loc in range(tr_n[0] - 1, -1, -1):  # downwards: removal moves the last entry into loc
        if tr_e[loc] < tr_min[0]:
            _trace_remove(tr_f, tr_e, pos, tr_n, loc)


@njit(cache=True)
def traces_accumulate(tr_f, tr_e, pos, tr_n, tr_min, feats, replacing):
    """``e_f += 1`` for each feature in ``feats`` (accumulating traces), or ``e_f = 1`` (``replacing``)."""
    cap = tr_f.shape[0]
    for j in range(feats.shape[0]):
        f = feats[j]
        loc = pos[f]
        if loc >= 0:
            if replacing:
                tr_e[loc] = 1.0
            else:
                tr_e[loc] += 1.0
        else:
            while tr_n[0] >= cap:  # no room: raise the threshold by 10% and cull (Sutton's IncreaseMinTrace)
                tr_min[0] *= 1.1
                _trace_cull(tr_f, tr_e, pos, tr_n, tr_min)
            loc = tr_n[0]
            tr_f[loc] = f
            tr_e[loc] = 1.0
            pos[f] = loc
            tr_n[0] = loc + 1


# --------------------------------------------------------------------------- values, actions, update


@njit(cache=True)
def q_values(W, F, Q):
    """``Q[a] = sum_j W[F[a, j]]``."""
    for a in range(F.shape[0]):
        s = 0.0
        for j in range(F.shape[1]):
            s += W[F[a, j]]
        Q[a] = s


@njit(cache=True)
def select_action(Q, epsilon, rng):
    """Epsilon-greedy on ``Q`` with uniform random tie-breaking, from the stream ``rng``."""
    if epsilon > 0.0:
        u = (next_u64(rng) >> np.uint64(11)) * (1.0 / 9007199254740992.0)
        if u < epsilon:
            return randint(rng, Q.shape[0])
    return argmax_tiebreak(Q, rng)


@njit(cache=True)
def sarsa_learn(W, tr_f, tr_e, pos, tr_n, tr_min, F, a, r, terminal, F_next, Q_next,
                step, gamma, lam, epsilon, replacing, rng):
    """One SARSA(lambda) update for the transition ``(s, a, r, s')``; returns ``a'`` (-1 if terminal).

    ``F[b]``: the features of ``(s, b)`` for each action ``b``; ``F_next[b]``: those of ``(s', b)``
    (unused when ``terminal``); ``Q_next`` receives ``Q(s', .)`` before the update; ``step = alpha / nT``.
    On entry the traces are those of the previous step already decayed by ``gamma * lambda`` (empty at
    an episode's start); the decay of this step's traces is fused into the weight-update pass, which
    is the same arithmetic as Sutton's decay at the top of the next step.
    """
    if replacing:  # Sutton's replacing traces also clear the other actions' traces of s
        for b in range(F.shape[0]):
            if b != a:
                for j in range(F.shape[1]):
                    loc = pos[F[b, j]]
                    if loc >= 0:
                        _trace_remove(tr_f, tr_e, pos, tr_n, loc)
    Fa = F[a]
    traces_accumulate(tr_f, tr_e, pos, tr_n, tr_min, Fa, replacing)
    q = 0.0
    for j in range(Fa.shape[0]):
        q += W[Fa[j]]
    delta = r - q
    a_next = -1
    if not terminal:
        q_values(W, F_next, Q_next)
        a_next = select_action(Q_next, epsilon, rng)
        delta += gamma * Q_next[a_next]
    s = step * delta
    factor = gamma * lam
    lo = tr_min[0]
    for loc in range(tr_n[0] - 1, -1, -1):  # downwards: a removal moves an already-visited entry into loc
        e = tr_e[loc]
        W[tr_f[loc]] += s * e
        e *= factor
        if e < lo:
            _trace_remove(tr_f, tr_e, pos, tr_n, loc)
        else:
            tr_e[loc] = e
    return a_next


@njit(cache=True)
def load_floats(obs, prev_obs, prev_action, window, window_action, n_intervals, n_actions, fl):
    """The tile coder's float inputs for a state; returns how many were written into ``fl``."""
    d = obs.shape[0]
    k = 0
    for i in range(d):
        fl[k] = (obs[i] + 1.0) * 0.5 * n_intervals
        k += 1
    if window == 1:
        for i in range(d):
            fl[k] = (prev_obs[i] + 1.0) * 0.5 * n_intervals
            k += 1
        if window_action:
            fl[k] = prev_action * n_actions / (n_actions - 1.0)
            k += 1
    return k


# --------------------------------------------------------------------------- trial kernels


class SarsaParams(NamedTuple):
    """What the SARSA kernels read of :class:`SarsaSettings` (built once by :meth:`SarsaSettings.params`)."""

    step: float  # alpha / nT
    gamma: float
    lam: float
    epsilon: float
    n_tilings: int
    n_intervals: int
    window: int
    window_action: bool
    replacing: bool
    memory: int
    rndseq: np.ndarray
    trace_cap: int
    min_trace: float
    w_init: float  # q_init / nT
    exact: bool  # collision-free tile index (index: exact) instead of Sutton's hashing


@njit(cache=True, inline="always")
def _tiles(exact, fl, nf, n_actions, n_tilings, memory, rndseq, keys, used, key, F):
    """The tiles of each action: Sutton's hashing, or the collision-free table (False when it is full)."""
    if exact:
        return tiles_per_action_exact(fl, nf, n_actions, n_tilings, memory, rndseq, keys, used, key, F)
    tiles_per_action(fl, nf, n_actions, n_tilings, memory, rndseq, F)
    return True


@njit(cache=True)
def run_trial(task, agent, n_episodes, seed, returns, steps):
    """One SARSA(lambda) trial; writes ``returns[e]`` and ``steps[e]`` for each episode ``e``.

    Returns False (the rest of ``returns`` NaN) if the collision-free table ran out of slots."""
    family, levels, block, max_steps = task.family, task.levels, task.block, task.max_steps
    obs_idx, obs_center, obs_half, n_actions = task.obs_idx, task.obs_center, task.obs_half, task.n_actions
    step, gamma, lam, epsilon = agent.step, agent.gamma, agent.lam, agent.epsilon
    n_tilings, n_intervals, window, window_action = agent.n_tilings, agent.n_intervals, agent.window, agent.window_action
    replacing, memory, rndseq, w_init = agent.replacing, agent.memory, agent.rndseq, agent.w_init
    trace_cap, min_trace, exact = agent.trace_cap, agent.min_trace, agent.exact
    d = obs_idx.shape[0]
    n_key = 2 * d + 3  # the most floats (2d + 1) and the tiling and action
    keys = np.empty((memory if exact else 1, n_key), dtype=np.int64)
    used = np.zeros(memory if exact else 1, dtype=np.bool_)
    key = np.empty(n_key, dtype=np.int64)
    W = np.full(memory, w_init)
    pos = np.full(memory, -1, dtype=np.int32)
    tr_f = np.empty(trace_cap, dtype=np.int64)
    tr_e = np.empty(trace_cap)
    tr_n = np.zeros(1, dtype=np.int64)
    tr_min = np.full(1, min_trace)
    state = np.zeros(MAX_STATE)
    obs = np.zeros(d)
    prev = np.zeros(d)
    fl = np.zeros(2 * d + 1)
    F = np.zeros((n_actions, n_tilings), dtype=np.int64)
    Fn = np.zeros((n_actions, n_tilings), dtype=np.int64)
    Q = np.zeros(n_actions)
    rng = np.empty(1, dtype=np.uint64)
    rng[0] = seed
    n_levels = levels.shape[0]
    for ep in range(n_episodes):
        params = levels[(ep // block) % n_levels]
        env_reset(family, state, params)
        env_observe(family, state, obs_idx, obs_center, obs_half, obs)
        traces_clear(tr_f, pos, tr_n)
        for i in range(d):
            prev[i] = obs[i]
        prev_a = 0.5 * (n_actions - 1)
        nf = load_floats(obs, prev, prev_a, window, window_action, n_intervals, n_actions, fl)
        if not _tiles(exact, fl, nf, n_actions, n_tilings, memory, rndseq, keys, used, key, F):
            returns[ep:] = np.nan
            return False
        q_values(W, F, Q)
        a = select_action(Q, epsilon, rng)
        total = 0.0
        t = 0
        while True:
            r, done = env_step(family, state, a, params)
            total += r
            t += 1
            for i in range(d):
                prev[i] = obs[i]
            env_observe(family, state, obs_idx, obs_center, obs_half, obs)
            if not done:
                nf = load_floats(obs, prev, float(a), window, window_action, n_intervals, n_actions, fl)
                if not _tiles(exact, fl, nf, n_actions, n_tilings, memory, rndseq, keys, used, key, Fn):
                    returns[ep:] = np.nan
                    return False
            a_next = sarsa_learn(W, tr_f, tr_e, pos, tr_n, tr_min, F, a, r, done, Fn, Q,
                                 step, gamma, lam, epsilon, replacing, rng)
            if done or t >= max_steps:
                break
            a = a_next
            F, Fn = Fn, F
        returns[ep] = total
        steps[ep] = t
    return True


@njit(parallel=True, cache=True)
def run_sarsa_trials(task, agent, n_trials, n_episodes, seed, first_trial, returns, steps, ok):
    """``n_trials`` independent trials (``prange``), numbered from ``first_trial``: trial ``first_trial + k``
    uses ``stream_seed(seed, 0, first_trial + k)``, so a run split into chunks of trials equals one run;
    ``ok[k]`` is False if its collision-free table ran out of slots."""
    for k in prange(n_trials):
        ok[k] = run_trial(task, agent, n_episodes, stream_seed(seed, 0, first_trial + k), returns[k], steps[k])


# --------------------------------------------------------------------------- Python face

_KEYS = ("alpha", "gamma", "lambda_", "epsilon", "tilings", "intervals", "window", "window_action", "traces", "q_init",
         "index")
_REQUIRED = _KEYS[:7]
TRACE_KINDS = ("accumulating", "replacing")
INDEX_KINDS = ("hashed", "exact")
_PREFIX = "agent.settings"


@dataclass(frozen=True)
class SarsaSettings:
    """Table 3's settings of one SARSA agent, validated."""

    alpha: float
    gamma: float
    lambda_: float
    epsilon: float
    tilings: int
    intervals: int
    window: int
    window_action: bool = True
    traces: str = "accumulating"  # the paper's; "replacing" (Sutton's demo) for comparison only
    q_init: float = 0.0  # initial Q(s, a) of every pair; the weights start at q_init / tilings
    index: str = "hashed"  # Sutton's hash_UNH into `memory` slots (tiles may share one) | exact: one slot per tile

    @property
    def step(self) -> float:
        """Per-weight step size ``alpha / nT`` (see the module docstring)."""
        return self.alpha / self.tilings

    def params(self, memory: int) -> SarsaParams:
        """The kernels' view of these settings with a hashed table of ``memory`` weights."""
        return SarsaParams(self.step, self.gamma, self.lambda_, self.epsilon, self.tilings, self.intervals, self.window,
                           self.window_action, self.traces == "replacing", int(memory), RNDSEQ, TRACE_CAP, MIN_TRACE,
                           self.q_init / self.tilings, self.index == "exact")

    @classmethod
    def from_mapping(cls, settings: Mapping) -> "SarsaSettings":
        if isinstance(settings, SarsaSettings):
            return settings
        require(hasattr(settings, "keys"), _PREFIX, f"must be a mapping of {list(_KEYS)}, got {type(settings).__name__}")
        unknown = sorted(str(k) for k in settings.keys() if k not in _KEYS)
        require(not unknown, f"{_PREFIX}.{unknown[0] if unknown else ''}", f"unknown setting; allowed: {list(_KEYS)}")
        for k in _REQUIRED:
            require(k in settings and settings[k] is not None, f"{_PREFIX}.{k}", "is required")

        def num(k):
            v = settings[k]
            if isinstance(v, bool):
                raise ConfigError(f"{_PREFIX}.{k}", f"must be a number, got {v!r}")
            try:
                x = float(v)
            except (TypeError, ValueError):
                raise ConfigError(f"{_PREFIX}.{k}", f"must be a number, got {v!r}") from None
            require(bool(np.isfinite(x)), f"{_PREFIX}.{k}", f"must be finite, got {v!r}")
            return x

        def integer(k):
            x = num(k)
            require(x == int(x), f"{_PREFIX}.{k}", f"must be an integer, got {settings[k]!r}")
            return int(x)

        alpha, gamma, lam, eps = num("alpha"), num("gamma"), num("lambda_"), num("epsilon")
        require(alpha > 0, f"{_PREFIX}.alpha", f"must be > 0, got {settings['alpha']!r}")
        require(0 <= gamma <= 1, f"{_PREFIX}.gamma", f"must be in [0, 1], got {settings['gamma']!r}")
        require(0 <= lam <= 1, f"{_PREFIX}.lambda_", f"must be in [0, 1], got {settings['lambda_']!r}")
        require(0 <= eps <= 1, f"{_PREFIX}.epsilon", f"must be in [0, 1], got {settings['epsilon']!r}")
        tilings = integer("tilings")
        require(tilings >= 1, f"{_PREFIX}.tilings", f"must be an integer >= 1, got {settings['tilings']!r}")
        intervals = integer("intervals")
        require(intervals >= 1, f"{_PREFIX}.intervals", f"must be an integer >= 1, got {settings['intervals']!r}")
        window = integer("window")
        require(window in (0, 1), f"{_PREFIX}.window", f"must be 0 or 1 (delay window size), got {settings['window']!r}")
        wa = settings.get("window_action", True)
        wa = True if wa is None else wa
        require(isinstance(wa, (bool, np.bool_)), f"{_PREFIX}.window_action", f"must be true or false, got {wa!r}")
        traces = settings.get("traces", "accumulating")
        traces = "accumulating" if traces is None else traces
        require(traces in TRACE_KINDS, f"{_PREFIX}.traces", f"must be one of {list(TRACE_KINDS)}, got {traces!r}")
        q_init = num("q_init") if settings.get("q_init") is not None else 0.0
        index = settings.get("index") or "hashed"
        require(index in INDEX_KINDS, f"{_PREFIX}.index", f"must be one of {list(INDEX_KINDS)}, got {index!r}")
        return cls(alpha, gamma, lam, eps, tilings, intervals, window, bool(wa), str(traces), q_init, str(index))


def run_sarsa(task: Task, settings: Mapping, n_trials: int, n_episodes: int, seed: int,
              memory: int = DEFAULT_MEMORY, first_trial: int = 0):
    """SARSA(lambda) on ``task``: ``(returns[T, E] float64, steps[T, E] int64)`` of trials ``first_trial``,
    ..., ``first_trial + T - 1`` (each its own random stream of ``seed``: chunks of trials equal one run).

    ``settings``: Table 3's keys ``alpha, gamma, lambda_, epsilon, tilings, intervals, window`` and, for
    ``window = 1``, ``window_action`` (default true). Observability comes with ``task`` (its ``obs_idx``).
    Invalid settings raise :class:`ConfigError` naming the key (``agent.settings.<key>``).
    """
    s = SarsaSettings.from_mapping(settings)
    require(isinstance(n_trials, (int, np.integer)) and n_trials >= 1, "evaluation.trials", f"must be an integer >= 1, got {n_trials!r}")
    require(isinstance(n_episodes, (int, np.integer)) and n_episodes >= 1, "evaluation.episodes", f"must be an integer >= 1, got {n_episodes!r}")
    require(isinstance(memory, (int, np.integer)) and 1 <= memory <= 2**31 - 1, "agent.memory", f"must be an integer in [1, 2^31 - 1], got {memory!r}")
    require(isinstance(first_trial, (int, np.integer)) and first_trial >= 0, "first_trial", f"must be an integer >= 0, got {first_trial!r}")
    returns = np.zeros((int(n_trials), int(n_episodes)))
    steps = np.zeros((int(n_trials), int(n_episodes)), dtype=np.int64)
    ok = np.ones(int(n_trials), dtype=np.bool_)
    run_sarsa_trials(task.params, s.params(memory), int(n_trials), int(n_episodes), np.uint64(int(seed) % 2**64),
                     np.int64(first_trial), returns, steps, ok)
    if not ok.all():
        raise ConfigError("agent.memory", f"{memory} slots are too few for the collision-free tile index (index: exact) "
                          f"in {int((~ok).sum())} of {int(n_trials)} trials; raise agent.memory")
    return returns, steps
