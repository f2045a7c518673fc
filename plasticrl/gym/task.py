"""Any gymnasium environment as a task (``task=gym task.id=<id>``): the plastic policy and its rule over
many gymnasium envs at once, one env per RL trial.

:func:`build_gym_task` turns ``cfg.task`` into a :class:`GymTask` after making one env to read its spaces:
the observation must be a flat ``Box``, the action space ``Discrete``; anything else, an unknown id, an env
that fails to make or a ``task.observe`` out of range is a one-line :class:`~plasticrl.errors.ConfigError`
naming the key (the CLI exits 2 before writing anything).

:class:`GymSimulator` has :class:`plasticrl.engine.simulate.Simulator`'s face (``run``, ``run_jobs``), so the
``evolve`` and ``rule`` agents (fitness, testing phase, resume, report) run on it unchanged. A batch of jobs
steps together: each step, one Python pass steps every live trial's env (:class:`EnvBatch`), then one call of
the agent-step kernel (:mod:`plasticrl.gym.agent`) updates every live trial's policy and rule and chooses the
next actions. Trials whose last episode ended drop out of the batch, so long trials never make short
ones step.

Semantics (docs/semantics.md, "Any gymnasium environment"):

* observation: the components ``task.observe`` (default all); ``task.scale=bounds`` maps a component whose Box
  bounds are finite onto [-1, 1] and passes the others as they are (so are bounds already [-1, 1]);
  ``task.scale=none`` passes every component as it is (:func:`plasticrl.gym.agent.obs_scaling`);
* the reward fed to the rule: the env's reward of the step, divided by ``task.reward_scale``, at every step
  including an episode's last; returns sum the raw rewards;
* episode end: ``terminated`` or ``truncated`` (the env's own time limit, which ``task.max_steps``
  replaces, or the env's own reason); the rule learns from the last transition either way, as the fused loop
  does at its step cap (``task.learn_on_truncation=false``: not from a truncated one), and the next episode
  starts from ``env.reset()`` (the policy's state reset per ``policy.reset_state``, weights carried);
* randomness: trial ``k`` of rule ``i`` resets its env with ``seed=env_seed(seed, i, k)`` at its first
  episode (later episodes continue the env's own generator) and draws its ties from
  ``stream_seed(seed, i, k)``, as the fused kernel does: numbers do not depend on threads, chunks or the
  batch a trial ran in, and resume gives identical tables.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any, Mapping

import numpy as np

from plasticrl.gym.agent import check_spaces, kernel_for, new_state, obs_scaling
from plasticrl.engine.branches import distinct_branches
from plasticrl.errors import ConfigError, as_number, require
from plasticrl.kernels.policy import synapse_order
from plasticrl.kernels.rng import mix64, stream_seed
from plasticrl.kernels.rule import RuleSettings

__all__ = ["GymSimulator", "GymTask", "build_gym_task", "env_seed", "is_gym_task"]

GYM_FAMILY = "gym"
GYM_AGENTS = ("rule", "evolve")  # the agents that run on task=gym (SARSA's tile coder and the reproduction need our kernels)
_ENV_SALT = np.uint64(0x243F6A8885A308D3)


def env_seed(seed: int, rule: int, trial: int) -> int:
    """The seed of trial ``trial`` of rule ``rule``'s env at its first reset (apart from its tie stream)."""
    return int(mix64(stream_seed(np.uint64(int(seed) % 2**64), int(rule), int(trial)) ^ _ENV_SALT))


def is_gym_task(cfg_task) -> bool:
    """Whether a task config is ``task=gym`` (``family: gym``)."""
    try:
        return str(cfg_task.get("family")) == GYM_FAMILY
    except AttributeError:
        return False


@dataclass(frozen=True)
class GymTask:
    """A gymnasium env as the agents see a task (name, dimensions, cap, reward scale) plus how to make it."""

    name: str
    id: str
    kwargs: tuple  # ((key, value), ...) passed to gymnasium.make
    obs_idx: np.ndarray  # int64: observed components of the Box
    obs_center: np.ndarray  # float64 per Box component
    obs_half: np.ndarray  # float64 per Box component (1.0 where a bound is infinite)
    n_obs: int  # components of the Box
    n_actions: int
    action_start: int  # Discrete(n, start): action index a is sent as start + a
    max_steps: int | None  # task.max_steps (None: the env's own limit, or none)
    env_max_steps: int | None  # the time limit of the env as made (its spec's)
    reward_scale: float
    learn_on_truncation: bool = True  # the rule learns from a truncated episode's last transition
    family: str = GYM_FAMILY
    box: bool = False  # a Box action space: n_actions continuous outputs mapped onto [action_low, action_high]
    action_low: np.ndarray | None = None  # float64 [n_actions] (Box)
    action_high: np.ndarray | None = None
    clip: float | None = None  # task.clip: each scaled observed component clipped to [-clip, clip]
    variant: tuple = ()  # task.variant: ((field, ((name, factor), ...)), ...), a changed body (plasticrl.gym.variant)
    deep: Any = None  # plasticrl.gym.deep.DeepSettings: the policy's shape off the paper's one layer (None: the paper's)

    @property
    def obs_dim(self) -> int:
        return int(self.obs_idx.shape[0])

    @cached_property
    def layout(self):
        """The deep policy's :class:`~plasticrl.kernels.deep.Layout` (the paper's one layer when ``deep`` is None)."""
        from plasticrl.kernels.deep import make_layout

        d = self.deep
        return make_layout(self.obs_dim, self.n_actions, d.hidden if d else (), d.recurrent if d else True,
                           d.order if d else "input", d.bias_position if d else "last")

    @property
    def n_synapses(self) -> int:
        """The policy's synapses: every action's output reads the observation, the bias and every output (a deep
        policy: every layer's, :mod:`plasticrl.kernels.deep`)."""
        if self.deep is not None:
            return int(self.layout.n_weights)
        return (self.obs_dim + 1 + self.n_actions) * self.n_actions

    def genome_size(self, rule) -> int:
        """The length of ``rule``'s weight vector on this task's policy."""
        if self.deep is not None:
            from plasticrl.kernels.deep import genome_size

            return genome_size(rule.form, self.deep.share, self.layout)
        return rule.size(self.n_synapses)

    def make_env(self):
        """One env of this task (``gymnasium.make(id, **kwargs)``, ``max_episode_steps=task.max_steps`` if set), its
        body changed by ``task.variant`` if one is set."""
        import gymnasium

        extra = {} if self.max_steps is None else {"max_episode_steps": int(self.max_steps)}
        env = gymnasium.make(self.id, **dict(self.kwargs), **extra)
        if self.variant:
            from plasticrl.gym.variant import apply_variant

            apply_variant(env, self.variant)
        return env

    def obs_bounds(self):
        """``(low, high)`` in the env's units that ``task.clip`` clips each Box component to (``None``: no clip)."""
        if self.clip is None:
            return None
        c = float(self.clip)
        return self.obs_center - c * self.obs_half, self.obs_center + c * self.obs_half


def _first_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0]}" if text else type(err).__name__


def _plain(value):
    from omegaconf import OmegaConf

    return OmegaConf.to_container(value, resolve=True) if OmegaConf.is_config(value) else value


def build_gym_task(cfg: Mapping[str, Any], deep=None) -> GymTask:
    """The :class:`GymTask` of ``cfg`` (``cfg.task`` of ``task=gym``); makes one env to read its spaces. ``deep``:
    a :class:`~plasticrl.gym.deep.DeepSettings` (the job's ``policy`` and ``rule`` off the paper's one layer), or
    None; a Box action space needs one (:func:`plasticrl.gym.deep.deep_settings` makes it for any job)."""
    try:
        import gymnasium
    except ImportError:
        raise ConfigError("task.id", "task=gym needs gymnasium: pip install 'plasticrl[gym]'") from None
    from plasticrl.gym import envs as gym_envs

    gym_envs.register_envs()  # our own tasks, plasticrl/<Task>-v0, are ids too
    env_id = cfg.get("id")
    require(isinstance(env_id, str) and env_id != "", "task.id",
            f"must be a gymnasium environment id (task=gym task.id=CartPole-v1), got {env_id!r}")
    kwargs = _plain(cfg.get("kwargs")) or {}
    require(isinstance(kwargs, Mapping), "task.kwargs", f"must be a mapping of gymnasium.make keywords, got {kwargs!r}")
    max_steps = cfg.get("max_steps")
    if max_steps is not None:
        max_steps = as_number(max_steps, "task.max_steps", low=1, integer=True)
    reward_scale = as_number(cfg.get("reward_scale", 1.0), "task.reward_scale", low=0, above=True)
    learn_trunc = cfg.get("learn_on_truncation", True)
    require(isinstance(learn_trunc, bool), "task.learn_on_truncation", f"must be true or false, got {learn_trunc!r}")
    extra = {} if max_steps is None else {"max_episode_steps": max_steps}
    try:
        env = gymnasium.make(env_id, **kwargs, **extra)
    except gymnasium.error.DependencyNotInstalled as err:
        extra_name = "mujoco" if "mujoco" in str(err).lower() else "box2d"
        raise ConfigError("task.id", f"{env_id!r} needs an optional dependency ({_first_line(err)}): "
                                     f"pip install 'plasticrl[{extra_name}]'") from None
    except gymnasium.error.Error as err:  # NameNotFound, VersionNotFound, NamespaceNotFound, ...
        raise ConfigError("task.id", f"unknown gymnasium environment {env_id!r} ({_first_line(err)})") from None
    except Exception as err:  # the env's own constructor failed (a bad keyword, a missing file, ...)
        key = "task.kwargs" if kwargs else "task.id"
        raise ConfigError(key, f"gymnasium.make({env_id!r}{''.join(f', {k}={v!r}' for k, v in kwargs.items())}) failed: "
                               f"{_first_line(err)}") from None
    clip = cfg.get("clip")
    if clip is not None:
        clip = float(as_number(clip, "task.clip", low=0, above=True))
    try:
        n_obs, n_actions, start, box = check_spaces(env.observation_space, env.action_space, "task.id", allow_box=True)
        idx, center, half = obs_scaling(env.observation_space, _plain(cfg.get("observe")), "task.observe",
                                         str(cfg.get("scale", "bounds")), "task.scale")
        env_limit = env.spec.max_episode_steps if env.spec is not None else None
        low = high = None
        if box:
            low = np.asarray(env.action_space.low, dtype=np.float64).reshape(-1).copy()
            high = np.asarray(env.action_space.high, dtype=np.float64).reshape(-1).copy()
        from plasticrl.gym.variant import parse_variant, apply_variant

        variant = parse_variant(_plain(cfg.get("variant")), "task.variant")
        if variant:
            apply_variant(env, variant)  # a name the body lacks is a one-line error here, before anything runs
    finally:
        env.close()
    if box:
        require(deep is not None, "task.id", f"{env_id!r} has a Box action space {env.action_space}: it runs on the deep "
                                             f"policy (plasticrl.gym.deep.deep_settings)")
        deep.check_box(env_id)
    name = cfg.get("name") or env_id
    return GymTask(name=str(name), id=env_id, kwargs=tuple(sorted(kwargs.items())), obs_idx=idx, obs_center=center,
                   obs_half=half, n_obs=n_obs, n_actions=n_actions, action_start=start, max_steps=max_steps,
                   env_max_steps=env_limit, reward_scale=float(reward_scale), learn_on_truncation=learn_trunc, box=box,
                   action_low=low, action_high=high, clip=clip, variant=variant,
                   deep=deep if (deep is not None and (box or not deep.is_paper)) else None)


def check_gym_agent(agent) -> None:
    """``agent`` must be one that runs on ``task=gym`` (:data:`GYM_AGENTS`)."""
    require(str(agent) in GYM_AGENTS, "agent", f"agent={agent} does not run on task=gym (its kernels are our own tasks'); "
                                               f"task=gym runs {' and '.join('agent=' + a for a in GYM_AGENTS)}")


def check_gym_job(cfg) -> None:
    """What ``task=gym`` refuses of the rest of the config (one-line errors naming the key)."""
    from omegaconf import OmegaConf

    check_gym_agent(OmegaConf.select(cfg, "agent.name"))
    mode = OmegaConf.select(cfg, "task.fitness.mode", default=None)  # unset: sampled, as evolve.prepare reads it
    require(mode in (None, "sampled"), "task.fitness.mode",
            f"{mode!r} enumerates the tie-break branches, which assumes the tie-breaks are a trial's only randomness; a "
            f"gymnasium env has its own, so task=gym takes task.fitness.mode=sampled")


class EnvBatch:
    """The envs of a batch of trials, one per trial, made once and reused from call to call.

    Why not ``gymnasium.vector.SyncVectorEnv``: it steps every sub-env at every step, so a batch whose trials
    run for different lengths (most do: 10 steps for a failing rule, 500 for a balancing one) would step the
    envs of finished trials until the longest ends, and its autoreset starts episodes that the trial never
    runs. Stepping the live trials' envs in one pass does only the work the trials need, with the same
    per-env ``reset(seed=...)`` seeding.
    """

    def __init__(self, task: GymTask):
        self.task = task
        self.envs: list = []

    def take(self, n: int) -> list:
        while len(self.envs) < n:
            self.envs.append(self.task.make_env())
        return self.envs[:n]

    def close(self) -> None:
        for env in self.envs:
            env.close()
        self.envs = []


class GymSimulator:
    """Runs rules on a :class:`GymTask`: :class:`plasticrl.engine.simulate.Simulator`'s face over gymnasium envs.

    No branch memoisation (``evaluation.memo`` is not read): copying a trial that repeats another's tie
    choices is exact only when the ties are a trial's only randomness, and a gymnasium env has its own.
    """

    memo = False
    max_ties = 64

    def __init__(self, task: GymTask, rule: RuleSettings = RuleSettings()):
        self.task = task
        self.rule = rule
        order = synapse_order(task.obs_dim, task.n_actions, rule.order_major, rule.bias_position)
        n_in = task.obs_dim + 1 + task.n_actions
        self.rows, self.cols = order // n_in, order % n_in
        self.n_synapses = task.n_synapses
        self.n_weights = rule.size(self.n_synapses)  # the genome's length (abcd_synapse: 5 per synapse)
        self.kernel = "gym"
        self._batch = None
        self.env_s = 0.0  # wall time spent inside the envs' step/reset (the bench's split)
        self.wall_s = 0.0  # wall time of run_jobs in all

    def __getstate__(self):  # Ray ships the simulator, not its envs
        state = dict(self.__dict__)
        state["_batch"] = None
        return state

    def _weights(self, weights) -> np.ndarray:
        from plasticrl.engine.simulate import Simulator

        return Simulator._weights(self, weights)  # the same check: the genome's length on this task, finite

    # The hooks a policy of another shape overrides (plasticrl.gym.deep.DeepSimulator): its state, its kernel's
    # call, the env's actions and the final weights' shape. The episode loop below is the same for every shape.

    def _new_state(self, W, job_row, job_rule, job_trial, seed):
        s64 = np.uint64(int(seed) % 2**64)
        return new_state(len(job_row), self.task.obs_dim, self.task.n_actions, self.rule,
                         [stream_seed(s64, int(r), int(t)) for r, t in zip(job_rule, job_trial)])

    def _stepper(self, S, W, job_row, scripts, n_scripts, logs, actions):
        """``step(live, obs, reward, learn, ended, begin, obs_start)``: one call of the kernel, actions into
        ``actions``; and ``env_actions()``, the actions as the envs take them."""
        task, rule = self.task, self.rule
        kernel = kernel_for(rule)
        args = (self.rows, self.cols, rule.reset_policy_state, task.obs_idx, task.obs_center, task.obs_half, task.reward_scale, W,
                job_row, S)
        start = task.action_start

        def step(live, obs, reward, learn, ended, begin, obs_start):
            kernel(*args, live, obs, reward, learn, ended, begin, obs_start, scripts, n_scripts, logs, actions)

        return step, lambda: (actions + start).tolist()

    def _final_shape(self) -> tuple:
        t = self.task
        return (t.n_actions, t.obs_dim + 1 + t.n_actions)

    def run_jobs(self, W: np.ndarray, job_row, job_rule, job_trial, n_episodes: int, seed: int, scripts=None, n_scripts=None,
                 timing: bool = False):
        """Simulate job ``j`` (trial ``job_trial[j]`` of rule ``W[job_row[j]]`` numbered ``job_rule[j]``) on its own
        env, every job stepping together; returns :class:`plasticrl.engine.simulate.Jobs` as the fused kernel's."""
        import time

        from plasticrl.engine.simulate import job_list, new_outputs

        t_start = time.perf_counter()
        task = self.task
        J, E = len(job_row), int(n_episodes)
        job_row, job_rule, job_trial, scripts, n_scripts = job_list(job_row, job_rule, job_trial, scripts, n_scripts)
        out = new_outputs(J, E, self.n_synapses, self.max_ties)
        if J == 0:
            return out
        W = np.ascontiguousarray(W, dtype=np.float64)
        S = self._new_state(W, job_row, job_rule, job_trial, seed)
        if self._batch is None:
            self._batch = EnvBatch(task)
        envs = self._batch.take(J)
        actions = np.zeros(J, dtype=np.int64)
        step, env_actions = self._stepper(S, W, job_row, scripts, n_scripts, out.logs, actions)
        bounds = task.obs_bounds()
        clip = (lambda o: np.clip(o, bounds[0], bounds[1])) if bounds is not None else (lambda o: o)  # noqa: E731
        D = task.n_obs
        obs, obs_start, reward = np.zeros((J, D)), np.zeros((J, D)), np.zeros(J)
        learn, ended, begin = np.zeros(J, dtype=np.bool_), np.zeros(J, dtype=np.bool_), np.ones(J, dtype=np.bool_)
        t_env = time.perf_counter()
        for j in range(J):
            obs_start[j] = clip(envs[j].reset(seed=env_seed(seed, job_rule[j], job_trial[j]))[0])
        env_s = time.perf_counter() - t_env
        live = np.arange(J, dtype=np.int64)
        step(live, obs, reward, learn, ended, begin, obs_start)
        learn[:], begin[:] = True, False
        cap = task.max_steps if task.max_steps is not None else np.iinfo(np.int64).max
        learn_trunc = task.learn_on_truncation
        returns, steps = out.returns, out.steps
        ep, t, total = [0] * J, [0] * J, [0.0] * J
        step_fns = [env.step for env in envs]
        reset_fns = [env.reset for env in envs]
        live_list = list(range(J))
        flagged: list = []  # trials whose episode ended at the previous step (their flags are set back first)
        while live_list:
            acts = env_actions()
            for j in flagged:
                ended[j], begin[j], learn[j] = False, False, True
            flagged = []
            still, obs_rows, rewards = [], [], []
            t_env = time.perf_counter()
            for j in live_list:
                o, r, term, trunc, _ = step_fns[j](acts[j])
                obs_rows.append(o)
                rewards.append(r)
                total[j] += r
                t[j] += 1
                if term or trunc or t[j] >= cap:
                    flagged.append(j)
                    ended[j] = True
                    learn[j] = term or learn_trunc
                    e = ep[j]
                    returns[j, e], steps[j, e] = total[j], t[j]
                    ep[j], total[j], t[j] = e + 1, 0.0, 0
                    if e + 1 < E:
                        obs_start[j] = clip(reset_fns[j]()[0])
                        begin[j] = True
                        still.append(j)
                else:
                    still.append(j)
            env_s += time.perf_counter() - t_env
            live = np.asarray(live_list, dtype=np.int64)
            obs[live] = clip(np.asarray(obs_rows, dtype=np.float64)) if bounds is not None else obs_rows  # one conversion (float32 rows become float64 exactly)
            reward[live] = rewards
            step(live, obs, reward, learn, ended, begin, obs_start)
            live_list = still
        out.final[:] = S.W
        out.n_logs[:] = np.where(S.n_tie <= self.max_ties, S.n_tie, -1)
        self.env_s += env_s
        self.wall_s += time.perf_counter() - t_start
        return out

    def run(self, weights: np.ndarray, n_trials: int, n_episodes: int, seed: int, first_trial: int = 0, first_rule: int = 0,
            memo: bool | None = None):
        """:meth:`plasticrl.engine.simulate.Simulator.run` on the gym task (``memo`` is not read: no memoisation)."""
        from plasticrl.engine.simulate import Rollout

        W = self._weights(weights)
        require(int(n_trials) >= 1, "evaluation.trials", f"must be an integer >= 1, got {n_trials}")
        require(int(n_episodes) >= 1, "evaluation.episodes", f"must be an integer >= 1, got {n_episodes}")
        P, T = W.shape[0], int(n_trials)
        rows = np.repeat(np.arange(P), T)
        jobs = self.run_jobs(W, rows, rows + int(first_rule), np.tile(np.arange(T), P) + int(first_trial), int(n_episodes), seed)
        source = np.arange(P * T).reshape(P, T)
        branches = np.array([distinct_branches(jobs, source[i]) for i in range(P)], dtype=np.int64)
        return Rollout(jobs.returns.reshape(P, T, -1), jobs.steps.reshape(P, T, -1),
                       jobs.final.reshape(P, T, *self._final_shape()), branches, P * T)
