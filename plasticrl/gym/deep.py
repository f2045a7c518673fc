"""Plastic policies off the paper's one layer on ``task=gym``: hidden layers, random starts, shared or per-layer
rules, static controls and Box actions (issue 35; docs/semantics.md, "Deep plastic policies").

:func:`deep_settings` reads ``policy.hidden``, ``policy.recurrent``, ``policy.init``, ``policy.init_scale`` and
``rule.share`` once, with a one-line error naming the key for anything the deep kernel cannot run; a job whose
settings are the paper's (no hidden layer, weights at ``policy.init_weight``, one shared rule, a Discrete env)
keeps the agent-step kernel it always ran on. :class:`DeepSimulator` is :class:`~plasticrl.gym.task.GymSimulator`
with the deep kernel (:mod:`plasticrl.kernels.deep`) in its step: the episode loop, the envs' seeding and every
table are the same.

Random starts (``policy.init=normal``: N(0, scale^2); ``uniform``: U(-scale, scale)) are drawn for trial ``k`` of
rule ``i`` from a generator seeded by :func:`init_seed` (its tie stream's seed, salted): the same weights whatever
the threads, chunks or batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from plasticrl.errors import ConfigError, as_number, require
from plasticrl.gym.task import GymSimulator
from plasticrl.kernels.deep import (DEEP_FORMS, SHARE_NAMES, deep_kernel, new_deep_state)
from plasticrl.kernels.policy import ARGMAX_NAMES, OUTPUT_NAMES
from plasticrl.kernels.rng import mix64, stream_seed
from plasticrl.kernels.rule import FORM_RULE_NAMES, PRE_NAMES, RESET_NAMES

__all__ = ["DeepSettings", "DeepSimulator", "INITS", "deep_settings", "init_seed", "initial_weights"]

INITS = ("ones", "normal", "uniform")
_INIT_SALT = np.uint64(0x13198A2E03707344)


def natural_share(form: int) -> str:
    """The sharing a rule form has when its config does not say: one coefficient set per synapse for
    ``abcd_synapse`` (form 5), one rule for every synapse otherwise (the paper)."""
    return "synapse" if form == 5 else "all"


@dataclass(frozen=True)
class DeepSettings:
    """The policy's shape and the rule's sharing (``policy.*``, ``rule.share``), validated."""

    hidden: tuple = ()
    recurrent: bool = True
    init: str = "ones"
    init_scale: float = 0.1
    init_weight: float = 1.0
    share: str = "all"
    form: int = 3
    order: str = "input"
    bias_position: str = "last"
    argmax: str = "net"
    output: str = "tanh"

    @property
    def is_paper(self) -> bool:
        """Whether the policy is the paper's one layer, every weight starting at ``init_weight``, one rule for all."""
        return self.hidden == () and self.recurrent and self.init == "ones" and self.share == natural_share(self.form) \
            and self.form != 0

    update: str = "async"

    def check_deep(self, update: str, why: str) -> None:
        """The deep kernel runs static, Eq. 3 and the ABCD rules, asynchronously (one-line errors naming the key)."""
        require(isinstance(self.form, int), "rule.form", f"a rule form of one's own ({getattr(self.form, 'name', '')!r}) "
                                                         f"runs on the paper's one-layer policy; {why} use a built-in rule")
        require(self.form in DEEP_FORMS, "rule", f"rule={FORM_RULE_NAMES.get(self.form, self.form)} reads a look-ahead "
                                                 f"through the one layer's weights (Eq. 1/2); {why} use rule=eq3, abcd, "
                                                 f"abcd_mod, abcd_synapse or static")
        require(update == "async", "rule.update", f"the synchronous update runs on the paper's one-layer policy with "
                                                  f"Discrete actions; {why} leave rule.update=async")

    def check_box(self, env_id: str) -> None:
        """A Box action space takes the tanh outputs as they are: the argmax readings mean nothing there."""
        self.check_deep(self.update, f"a Box action space ({env_id!r}) runs on the deep kernel:")
        require(self.output == "tanh", "policy.output", f"{env_id!r} has a Box action space: every output is an action "
                                                        f"component, so there is no winner; leave policy.output=tanh")
        require(self.argmax == "net", "policy.argmax", f"{env_id!r} has a Box action space: no argmax is taken; leave "
                                                       f"policy.argmax=net")


def _hidden(value) -> tuple:
    from omegaconf import OmegaConf

    if OmegaConf.is_config(value):
        value = OmegaConf.to_container(value, resolve=True)
    ok = isinstance(value, (list, tuple)) and all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in value)
    require(ok, "policy.hidden", f"must be a list of hidden layer sizes, each an integer >= 1 ([] : the paper's policy, no "
                                 f"hidden layer; [128,64]), got {value!r}")
    return tuple(int(v) for v in value)


def deep_settings(cfg, rule) -> DeepSettings:
    """``cfg.policy`` and ``cfg.rule``'s shape keys as :class:`DeepSettings` (``rule``: the job's
    :class:`~plasticrl.kernels.rule.RuleSettings`). Refuses, naming the key, what the deep kernel cannot run."""
    from omegaconf import OmegaConf

    from plasticrl.config import flag, setting

    hidden = _hidden(setting(cfg, "policy.hidden"))
    recurrent = flag(setting(cfg, "policy.recurrent"), "policy.recurrent")
    init = setting(cfg, "policy.init")
    require(init in INITS, "policy.init", f"must be one of {list(INITS)}, got {init!r}")
    scale = float(as_number(setting(cfg, "policy.init_scale"), "policy.init_scale", low=0, above=True))
    form = rule.form if rule.outside else int(rule.form)
    # rule.share lives in each rule's YAML; a rule config of one's own without it shares as its form can
    share = OmegaConf.select(cfg, "rule.share", default=None) or natural_share(form)
    require(share in SHARE_NAMES, "rule.share", f"must be one of {list(SHARE_NAMES)}, got {share!r}")
    if form == 5:
        require(share == "synapse", "rule.share", f"rule=abcd_synapse is one coefficient set per synapse (share=synapse), "
                                                  f"got {share!r}; rule=abcd shares one set (share=all or layer)")
    elif form == 4:
        require(share != "synapse", "rule.share", "one ABCD set per synapse is rule=abcd_synapse")
    elif form == 0:
        require(share == "all", "rule.share", f"rule=static has no rule to share, got {share!r}")
    else:
        require(share != "synapse", "rule.share", f"one Eq. {form} rule per synapse is not built: rule.share=all or layer")
    d = DeepSettings(hidden, recurrent, str(init), scale, float(rule.init_weight), str(share), form, rule.order_major,
                     rule.bias_position, rule.argmax, rule.output, rule.update)
    if not d.is_paper:
        d.check_deep(rule.update, "off the paper's policy (policy.hidden, policy.init, rule.share, rule=static):")
    return d


def check_fused(cfg, rule) -> None:
    """On our own tasks (their fused kernels are the paper's one layer) refuse every deep setting, naming it."""
    d = deep_settings(cfg, rule)
    if d.is_paper:
        return
    key = ("policy.hidden" if d.hidden else "policy.recurrent" if not d.recurrent else "policy.init" if d.init != "ones"
           else "rule" if d.form == 0 else "rule.share")
    raise ConfigError(key, "runs on task=gym (our tasks' fused kernels are the paper's one-layer policy); ours are "
                           "gymnasium ids too: task=gym task.id=plasticrl/MountainCar-v0")


def init_seed(seed: int, rule: int, trial: int) -> int:
    """The seed of the random starting weights of trial ``trial`` of rule ``rule`` (apart from its tie stream)."""
    return int(mix64(stream_seed(np.uint64(int(seed) % 2**64), int(rule), int(trial)) ^ _INIT_SALT))


def initial_weights(d: DeepSettings, n_weights: int, W, job_row, job_rule, job_trial, seed: int) -> np.ndarray:
    """Each job's starting policy weights ``[J, n_weights]``: a static rule's genome; ``init_weight`` everywhere
    (``ones``); or a draw from the job's own generator (``normal``, ``uniform``)."""
    J = len(job_row)
    if d.form == 0:
        return np.ascontiguousarray(W[job_row], dtype=np.float64)
    if d.init == "ones":
        return np.full((J, n_weights), d.init_weight)
    out = np.empty((J, n_weights))
    for j in range(J):
        g = np.random.Generator(np.random.PCG64(init_seed(seed, job_rule[j], job_trial[j])))
        out[j] = g.normal(0.0, d.init_scale, n_weights) if d.init == "normal" else g.uniform(-d.init_scale, d.init_scale, n_weights)
    return out


class DeepSimulator(GymSimulator):
    """:class:`~plasticrl.gym.task.GymSimulator` over the deep kernel: any depth, Discrete or Box actions."""

    def __init__(self, task, rule):
        self.task = task
        self.rule = rule
        self.layout = task.layout
        self.n_synapses = int(self.layout.n_weights)
        self.n_weights = task.genome_size(rule)
        self.kernel = "deep"
        self._batch = None
        self.env_s = 0.0
        self.wall_s = 0.0
        d = task.deep
        # the kernel's switches, not the compiled kernel: the simulator pickles (Ray ships it), a numba closure does not
        self._switches = (int(rule.form), SHARE_NAMES[d.share], bool(task.box), ARGMAX_NAMES[rule.argmax],
                          OUTPUT_NAMES[rule.output], PRE_NAMES[rule.recurrent_pre], RESET_NAMES[rule.state_reset],
                          rule.modulation == "reward", rule.normalise == "max_abs")

    def _new_state(self, W, job_row, job_rule, job_trial, seed):
        s64 = np.uint64(int(seed) % 2**64)
        W0 = initial_weights(self.task.deep, self.n_synapses, W, job_row, job_rule, job_trial, seed)
        return new_deep_state(W0, self.layout, self.task.n_actions, [stream_seed(s64, int(r), int(t)) for r, t in zip(job_rule, job_trial)])

    def _stepper(self, S, W, job_row, scripts, n_scripts, logs, actions):
        task, lay = self.task, self.layout
        J, A = len(job_row), task.n_actions
        box_actions = np.zeros((J, A))
        low = task.action_low if task.box else np.zeros(A)
        high = task.action_high if task.box else np.zeros(A)
        args = (lay.lay, lay.rows, lay.cols, lay.s_off, self.rule.reset_policy_state, task.obs_idx, task.obs_center, task.obs_half,
                task.reward_scale, W, job_row, S)
        kernel = deep_kernel(*self._switches)

        def step(live, obs, reward, learn, ended, begin, obs_start):
            kernel(*args, live, obs, reward, learn, ended, begin, obs_start, scripts, n_scripts, logs, low, high, actions, box_actions)

        if task.box:
            return step, lambda: list(box_actions)
        start = task.action_start
        return step, lambda: (actions + start).tolist()

    def _final_shape(self) -> tuple:
        return (self.n_synapses,)
