"""Every identity a run carries, in one place: what shapes its numbers (:func:`run_id`), what a checkpoint must match
to resume (:func:`config_hash`), the task the kernels simulate (:func:`task_fingerprint`), and the one digest they
and the other keys (a reproduction's parts, a test phase's chunks, a general rule's checkpoint) are made with
(:func:`digest`). Leaving a key out of an id where it changes no number keeps the ids of runs made before it
existed (:func:`drop_unset_target`)."""

import hashlib
import json

import numpy as np
from omegaconf import DictConfig, OmegaConf

from plasticrl.engine.simulate import DEFAULT_MATH
from plasticrl.config import setting


def canonical(value) -> str:
    """``value`` as the JSON every identity digests: keys sorted, anything not JSON as its ``str``."""
    return json.dumps(value, sort_keys=True, default=str)


def digest_text(text: str, n: int = 16) -> str:
    """The first ``n`` hex digits of the SHA-256 of ``text``."""
    return hashlib.sha256(text.encode()).hexdigest()[:n]


def digest(value, n: int = 16) -> str:
    """The first ``n`` hex digits of the SHA-256 of :func:`canonical` ``value``."""
    return digest_text(canonical(value), n)


#: Keys that never change a run's numbers (display, parallelism, where results go): left out of run_id.
NOT_SHAPING = ("hydra", "threads", "ray")
NOT_SHAPING_EVALUATION = ("progress", "backend", "memo")  # and "kernel" unless lanes_fast, "math" unless portable


#: Per agent, the config nodes that shape its numbers; the others (the baseline's settings for an evolve run,
#: the reproduction's parts and profile, ...) cannot, so editing them leaves finished runs' ids alone.
#: Agents not listed (reproduce, transfer, general): every node but :data:`NOT_SHAPING`.
SHAPING_NODES = {
    "evolve": ("agent", "task", "optimizer", "rule", "policy", "evolution", "evaluation", "seed", "observability"),
    "rule": ("agent", "task", "rule", "policy", "evaluation", "seed", "observability"),
    "sarsa": ("agent", "task", "sarsa", "evaluation", "seed", "observability"),
}


def drop_unset_target(body: dict) -> dict:
    """Leave out of an id what changes no number by itself: ``evolution.target`` while it is null (a run without a
    target is the run it was before the key existed, so its id and checkpoint stay valid), ``task.max_return``
    (it reaches the numbers only as the target's default, which the id holds resolved), ``evolution.select`` and
    ``evolution.validation`` under ``select=best_ever`` (validation is then not run), and ``optimizer.scheme`` and
    ``optimizer.stagnation`` under ``scheme=jmlr`` (the stagnation rule is the released scheme's), task=gym's
    ``task.clip`` and ``task.variant`` while null, and the paper's policy shape (:func:`drop_paper_shape`): runs from
    before those keys keep their ids and checkpoints."""
    evo, task, opt = body.get("evolution"), body.get("task"), body.get("optimizer")
    if isinstance(evo, dict) and evo.get("target", 0) is None:
        evo.pop("target")
    if isinstance(evo, dict) and evo.get("select", "best_ever") == "best_ever":
        evo.pop("select", None)
        evo.pop("validation", None)
    if isinstance(opt, dict) and opt.get("scheme", "jmlr") == "jmlr":
        opt.pop("scheme", None)
        opt.pop("stagnation", None)
    if isinstance(task, dict):
        task.pop("max_return", None)
        for key in ("clip", "variant"):  # task=gym's: null is the env as it is
            if key in task and task[key] is None:
                task.pop(key)
    drop_paper_shape(body)
    return body


#: The policy's and the rule's shape keys at the paper's settings (issue 35): left out of ids, so every run from
#: before the keys keeps its id and checkpoint.
PAPER_SHAPE = {"policy": {"hidden": [], "recurrent": True, "init": "ones"}}


def drop_paper_shape(body: dict) -> None:
    from plasticrl.gym.deep import natural_share

    pol, rule = body.get("policy"), body.get("rule")
    if isinstance(pol, dict):
        for key, value in PAPER_SHAPE["policy"].items():
            if key in pol and pol[key] == value:
                pol.pop(key)
        if "init" not in pol:  # the scale of a random start means nothing under init=ones
            pol.pop("init_scale", None)
    if isinstance(rule, dict) and "share" in rule:
        if rule["share"] == natural_share(rule.get("form")):
            rule.pop("share")


def shaping_body(cfg: DictConfig, keep: tuple[str, ...] | None = None) -> dict:
    """The resolved config that :func:`run_id` digests: the nodes ``keep`` (default: the agent's
    :data:`SHAPING_NODES`, or every node), less display and parallelism settings."""
    body = OmegaConf.to_container(cfg, resolve=True)
    keep = keep or SHAPING_NODES.get(str(OmegaConf.select(cfg, "agent.name")))
    if keep is not None:
        body = {k: v for k, v in body.items() if k in keep}
    for key in NOT_SHAPING:
        body.pop(key, None)
    for key in NOT_SHAPING_EVALUATION:
        body.get("evaluation", {}).pop(key, None)
    drop_unset_target(body)
    if body.get("evaluation", {}).get("kernel") != "lanes_fast":
        body.get("evaluation", {}).pop("kernel", None)
    if body.get("evaluation", {}).get("math") == DEFAULT_MATH:  # the ids of runs from before the key stay as they were
        body["evaluation"].pop("math")
    return body



def run_id(cfg: DictConfig) -> str:
    """A short id of everything that shapes a run's numbers (the resolved config less display and
    parallelism settings, and less the nodes the agent does not read: :data:`SHAPING_NODES`): two runs
    with the same id give the same tables."""
    return digest(shaping_body(cfg), 12)


#: The config nodes that shape training: a checkpoint resumes only under the same values.
TRAINING_KEYS = ("task", "optimizer", "rule", "policy", "evolution", "seed", "observability")


def config_hash(cfg: DictConfig) -> str:
    """What must match for a checkpoint to be resumed: the training groups (:data:`TRAINING_KEYS`).

    The progress display, the backend, the thread count, the test phase, the baseline's and the
    reproduction's settings live outside them and may change.
    """
    whole = OmegaConf.to_container(cfg, resolve=True)  # resolved whole: evolution.validation reads evaluation.*
    keep = drop_unset_target({k: v for k, v in whole.items() if k in TRAINING_KEYS})
    if OmegaConf.select(cfg, "evaluation.kernel") == "lanes_fast":  # the one kernel whose numbers differ
        keep["kernel"] = "lanes_fast"
    math = setting(cfg, "evaluation.math")
    if math != DEFAULT_MATH:  # libm's checkpoints resume as before
        keep["math"] = str(math)
    return digest(keep)


def task_fingerprint(task) -> str:
    """A digest of the task the kernels simulate: its family, physics per level, schedule, step cap, observed
    variables and their scaling, action count and reward scale (for a gymnasium task: its id, arguments,
    observation, actions, caps and reward scale). Kept in the checkpoint, so that training made on another task
    is refused even where the config is the same: a job whose code built the task otherwise (session 13's
    per-task profile ran cart pole with 2 actions under a config that says 3, and its resumed checkpoints and
    finished cells were taken as this run's)."""
    from plasticrl.kernels.envs.family import FamilyHandle

    if hasattr(task, "params"):  # our task families: exactly what the trial kernels read
        p = task.params
        family = p.family.name if isinstance(p.family, FamilyHandle) else int(p.family)
        head = [family, int(p.block), int(p.max_steps), int(p.n_actions), float(p.reward_scale)]
        arrays = (p.levels, p.obs_idx, p.obs_center, p.obs_half)
    else:  # plasticrl.gym.task.GymTask
        head = [str(task.id), repr(task.kwargs), int(task.n_actions), int(task.action_start), task.max_steps,
                float(task.reward_scale), bool(task.learn_on_truncation)]
        arrays = (task.obs_idx, task.obs_center, task.obs_half)
    h = hashlib.sha256(json.dumps([str(task.name), int(task.n_synapses), *head]).encode())
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]
