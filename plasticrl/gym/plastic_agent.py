"""An evolved rule and its plastic policy in one's own loop: :class:`PlasticAgent` (``plasticrl.PlasticAgent``).

It steps through the simulator ``task=gym`` builds for the same settings (:class:`~plasticrl.gym.task.GymSimulator`,
or :class:`~plasticrl.gym.deep.DeepSimulator` off the paper's one layer), a batch of one: the numbers are the
kernels' own (tests/test_gym_task.py, tests/test_deep.py).
"""

import numpy as np

from plasticrl.errors import require
from plasticrl.gym.agent import check_spaces, obs_scaling
from plasticrl.kernels.rule import RuleSettings

__all__ = ["PlasticAgent"]


class PlasticAgent:
    """An evolved rule and its plastic policy for one's own loop: ``step(obs, reward) -> action``.

    ``weights``: the rule's weight vector (a saved rule's, Table 4's); ``observation_space`` a flat ``Box``,
    ``action_space`` a ``Discrete`` or a flat ``Box`` (gymnasium spaces); ``rule_settings``:
    :class:`~plasticrl.kernels.rule.RuleSettings`' fields (``form``, ``window``, ``state_reset``, ``order_major``,
    ``output``, ``update``, ...; defaults the package's) plus ``observe`` (the observed components, default all),
    ``scale`` (``bounds``, ``none``: :func:`obs_scaling`), ``clip`` (``task.clip``), ``reward_scale`` (the rule sees
    ``reward / reward_scale``), ``seed``, ``rule_index`` and ``trial`` (the tie-break stream is
    ``stream_seed(seed, rule_index, trial)``, as trial ``trial`` of rule ``rule_index`` in
    :class:`~plasticrl.engine.simulate.Simulator`). Observations are scaled by the Box bounds as ``task=gym`` scales them.
    The policy's shape (``policy.*``, ``rule.share``; :mod:`plasticrl.kernels.deep`): ``hidden`` (layer sizes),
    ``recurrent``, ``init`` (``ones``, ``normal``, ``uniform``), ``init_scale``, ``share``; off the paper's one layer,
    or on a Box action space, the deep kernel runs.

    * ``step(obs, reward)``: ``reward`` is the one that followed the previous action (ignored at an episode's
      first step: pass 0); returns the action (``action_space.start + index``, or a Box's float vector);
    * ``end_episode(obs, reward)``: the episode ended (terminated or truncated) at ``obs`` paying ``reward``; the
      rule learns from that last transition and the next ``step`` begins a new episode;
    * ``reset_trial(trial=None)``: a new trial (weights back to their start, every state zero), drawing from
      stream ``trial`` (default: the next one).

    Each call runs the kernel ``task=gym`` runs (a batch of one, through the same simulator's step), so the numbers
    are the kernels'.
    """

    def __init__(self, weights, observation_space, action_space, observe=None, reward_scale: float = 1.0, seed: int = 0,
                 rule_index: int = 0, trial: int = 0, scale: str = "bounds", clip: float | None = None, hidden=(),
                 recurrent: bool = True, init: str = "ones", init_scale: float = 0.1, share: str | None = None, **rule_settings):
        from omegaconf import OmegaConf

        from plasticrl.gym.deep import DeepSimulator, deep_settings
        from plasticrl.gym.task import GymSimulator, GymTask

        self.rule = RuleSettings(**rule_settings)
        w = np.ascontiguousarray(np.atleast_2d(np.asarray(weights, dtype=np.float64)))
        self.n_obs, self.n_actions, self.action_start, box = check_spaces(observation_space, action_space, allow_box=True)
        self.obs_idx, self.obs_center, self.obs_half = obs_scaling(observation_space, observe, "observe", scale, "scale")
        shape = {"policy": {"hidden": list(hidden), "recurrent": recurrent, "init": init, "init_scale": init_scale}}
        if share is not None:
            shape["rule"] = {"share": share}
        deep = deep_settings(OmegaConf.create(shape), self.rule)
        if box:
            deep.check_box("action_space")
        require(float(reward_scale) > 0, "reward_scale", f"must be > 0, got {reward_scale!r}")
        low = np.asarray(action_space.low, dtype=np.float64).reshape(-1) if box else None
        high = np.asarray(action_space.high, dtype=np.float64).reshape(-1) if box else None
        task = GymTask(name="agent", id="", kwargs=(), obs_idx=self.obs_idx, obs_center=self.obs_center, obs_half=self.obs_half,
                       n_obs=self.n_obs, n_actions=self.n_actions, action_start=self.action_start, max_steps=None,
                       env_max_steps=None, reward_scale=float(reward_scale), box=box, action_low=low, action_high=high,
                       clip=None if clip is None else float(clip), deep=None if (deep.is_paper and not box) else deep)
        self._sim = DeepSimulator(task, self.rule) if task.deep is not None else GymSimulator(task, self.rule)
        n_weights = self._sim.n_weights  # abcd_synapse: 5 per synapse of this policy; static: its synapses
        require(w.shape == (1, n_weights), "weights",
                f"a rule of form {self.rule.form} (window {self.rule.window}) has {n_weights} weights on this policy, got shape "
                f"{np.shape(weights)}")
        require(bool(np.all(np.isfinite(w))), "weights", "must be finite numbers")
        self.weights = w
        self.box = box
        self.reward_scale = float(reward_scale)
        self.seed, self.rule_index = int(seed), int(rule_index)
        self._bounds = task.obs_bounds()
        self._row = np.zeros(1, dtype=np.int64)
        self._live = np.zeros(1, dtype=np.int64)
        self._obs = np.zeros((1, self.n_obs))
        self._obs_start = np.zeros((1, self.n_obs))
        self._reward = np.zeros(1)
        self._flags = np.zeros((3, 1), dtype=np.bool_)  # learn, ended, begin
        self.reset_trial(int(trial))

    def reset_trial(self, trial: int | None = None) -> None:
        """Start a new trial: fresh weights and states, the tie-break stream of ``trial`` (default the next)."""
        self.trial = self.trial + 1 if trial is None else int(trial)
        rule, tr = np.array([self.rule_index], dtype=np.int64), np.array([self.trial], dtype=np.int64)
        self.state = self._sim._new_state(self.weights, self._row, rule, tr, self.seed)
        scripts, n_scripts = np.zeros((1, 1), dtype=np.int64), np.zeros(1, dtype=np.int64)
        self._actions = np.zeros(1, dtype=np.int64)
        self._step, self._env_actions = self._sim._stepper(self.state, self.weights, self._row, scripts, n_scripts,
                                                           np.zeros((1, 0, 3), dtype=np.int64), self._actions)
        self.in_episode = False

    @property
    def policy_weights(self) -> np.ndarray:
        """The policy's current weights (a copy): ``[n_actions, n_obs_seen + 1 + n_actions]`` on the paper's one
        layer, flat (layer after layer, :class:`~plasticrl.kernels.deep.Layout`) on a deep one."""
        return self.state.W[0].reshape(self._sim._final_shape()).copy()

    def _call(self, obs, reward, learn: bool, ended: bool, begin: bool):
        o = np.asarray(obs, dtype=np.float64).reshape(-1)
        require(o.shape[0] == self.n_obs, "obs", f"must have {self.n_obs} components (the observation space's), got {o.shape[0]}")
        if self._bounds is not None:
            o = np.clip(o, self._bounds[0], self._bounds[1])
        if begin:
            self._obs_start[0] = o
        else:
            self._obs[0] = o
        self._reward[0] = float(reward)
        f = self._flags
        f[0, 0], f[1, 0], f[2, 0] = learn, ended, begin
        self._step(self._live, self._obs, self._reward, f[0], f[1], f[2], self._obs_start)
        a = self._env_actions()[0]
        return np.array(a) if self.box else a

    def step(self, obs, reward: float = 0.0):
        """The action for ``obs``; ``reward`` followed the previous action (ignored at an episode's first step)."""
        if not self.in_episode:
            self.in_episode = True
            return self._call(obs, 0.0, False, False, True)
        return self._call(obs, reward, True, False, False)

    def end_episode(self, obs, reward: float, learn: bool = True) -> None:
        """The episode ended at ``obs`` with ``reward`` (the last transition); the rule learns from it (unless
        ``learn`` is false: ``task.learn_on_truncation=false``'s reading of a truncated episode)."""
        if not self.in_episode:
            raise RuntimeError("end_episode() before any step() of the episode")
        self._call(obs, reward, bool(learn), True, False)
        self.in_episode = False
