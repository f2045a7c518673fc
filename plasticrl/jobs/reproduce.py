"""``agent=reproduce``: one task's share of the paper's tables and figures, part by part.

Parts (``reproduction.parts``, from ``conf/reproduction/<task>.yaml``): ``evolve`` (training + testing
of the gen-0 and best rules, :mod:`.evolve`, once per seed: ``agent.seeds`` runs with seeds ``seed``,
``seed + 1``, ...; the first in ``evolve/``, the others in ``evolve_s<seed>/``), ``paper`` (Table 4's rule), ``sarsa_full`` /
``sarsa_partial`` (the baseline), ``sarsa_full_replacing`` (full-state SARSA with Sutton's replacing
traces and a collision-free tile index, the variant whose numbers match the paper's; its own column
beside the paper's stated "SARSA (full)"),
``profile`` (added after the evolve parts when ``reproduction.profile`` names a reading: the evolved
cells again under the task's "closest to the paper" reading, a labelled per-task profile, not the
paper's setting; its runs in ``.profile/s<seed>/``, its table ``profile/online.parquet`` with the agents
``rule_profile_gen0`` / ``rule_profile`` and the reading in a column),
``generalisation`` (Figure 2B: the evolved NS rule on ``reproduction.generalisation``'s schedule) and
``table1`` (Table 1). Each part writes into ``<run dir>/<part>/``; a part whose table exists is skipped
and training resumes from its checkpoint, so a rerun continues where the last one stopped. A finished part
records the settings it was made with (``part.json``: a digest per config node it reads, and of its task,
:func:`part_key`), and a rerun whose settings for that part differ is refused in one line naming the
nodes, never mixed into the report (a part finished before the file is taken as it is, and stamped). The report
(:mod:`plasticrl.report`) reads the tables back from the folders.

Every part's wall time is appended to ``<run dir>/parts.csv`` (:func:`plasticrl.runtime.io.log_part`: one row per part
and run of the command, ``ran`` or ``done earlier``), so a reproduction resumed over several runs still gives each part's
whole cost (:func:`plasticrl.report.report.part_costs`).
"""

import json
import shutil
import time
from pathlib import Path

import pandas as pd
from omegaconf import DictConfig, OmegaConf

from plasticrl.config import config_int, reading_overlay
from plasticrl.kernels.envs import Task, build_task, with_schedule
from plasticrl.errors import ConfigError, require
from plasticrl.runtime.io import load_rule, log_part, read_table, with_run, write_parquet, write_text
from plasticrl.analysis.paper import PAPER_COLUMN_FOR_AGENT, TABLE4
from plasticrl.sarsa import SarsaSettings
from plasticrl.jobs import evolve, identity
from plasticrl.jobs.identity import shaping_body, task_fingerprint
from plasticrl.jobs.common import (Job, Result, TestSpec, make_simulator, rule_settings, run_test_phase, summary_line,
                     test_spec)
from plasticrl.jobs.rule import paper_weights
from plasticrl.jobs.sarsa import sarsa_online

PARTS = ("evolve", "profile", "paper", "sarsa_full", "sarsa_partial", "sarsa_full_replacing", "generalisation", "table1")


#: The table whose presence marks a part done (the others: online.parquet).
PART_TABLE = {"generalisation": "generalisation.parquet", "table1": "table1.parquet"}

#: The evolve job's agents under the per-task profile.
PROFILE_AGENTS = {"rule_gen0": "rule_profile_gen0", "rule_final": "rule_profile"}


#: The file in a part's folder naming the settings the part was made with (:func:`part_key`).
PART_KEY = "part.json"

_EVOLVED = ("task", "optimizer", "rule", "policy", "evolution", "evaluation", "seed", "observability")
#: Per part, the config nodes its numbers depend on (dotted paths; SARSA's ``sarsa.<observability>`` is added).
PART_NODES = {
    "evolve": _EVOLVED,
    "profile": _EVOLVED,
    "paper": ("task", "rule", "policy", "evaluation", "seed", "observability"),
    "sarsa": ("task", "evaluation", "seed", "agent.memory"),
    "generalisation": _EVOLVED + ("reproduction.generalisation",),
    "table1": ("agent.table1", "seed"),
}


def part_key(cfg: DictConfig, nodes: tuple[str, ...], task=None, **extra) -> dict[str, str]:
    """What a part's numbers depend on: a short digest of each config node in ``nodes`` (as :func:`run_id` sees
    it: display and parallelism settings left out), of the task the kernels simulate, and of ``extra``."""
    body = shaping_body(cfg, keep=tuple({n.split(".")[0] for n in nodes}))

    def digest(value):
        return identity.digest(value, 12)

    key = {}
    for node in nodes:
        value = body
        for name in node.split("."):
            value = value.get(name) if isinstance(value, dict) else None
        key[node] = digest(value)
    if task is not None:
        key["task (as simulated)"] = task_fingerprint(task)
    key.update({k: digest(v) for k, v in extra.items()})
    return key


def stamp_part(d: Path, key: dict[str, str]) -> None:
    write_text(d / PART_KEY, json.dumps(key, indent=1, sort_keys=True) + "\n")


def check_part(d: Path, part: str, key: dict[str, str]) -> bool:
    """A finished part in ``d`` made with ``key``'s settings stands; one made with others is refused (one line,
    naming the nodes that differ). True where ``d`` has no :data:`PART_KEY` (finished before it): it is taken
    and is to be stamped with ``key``."""
    path = d / PART_KEY
    if not path.exists():
        return True
    try:
        recorded = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, OSError, UnicodeDecodeError):
        recorded = None
    if not isinstance(recorded, dict):
        raise ConfigError("hydra.sweep.dir", f"{path} is not a part key (JSON of settings digests); remove {d} to run "
                                             f"the {part} part again")
    differ = sorted(k for k in set(key) | set(recorded) if key.get(k) != recorded.get(k))
    if differ:
        raise ConfigError("hydra.sweep.dir", f"{d} holds the {part} part made with other settings ({', '.join(differ)} "
                                             f"differ); remove its {PART_TABLE.get(part, 'online.parquet')} to run it "
                                             f"again with these (an evolved cell's training resumes from its checkpoint "
                                             f"where its training settings are these), or choose another hydra.sweep.dir")
    return False


def generalisation_task(cfg: DictConfig) -> tuple[Task, int]:
    """The task with Figure 2B's schedule (``reproduction.generalisation``) and its number of episodes."""
    g = OmegaConf.select(cfg, "reproduction.generalisation")
    require(g is not None, "reproduction.generalisation", f"task {cfg.task.name!r} defines no generalisation schedule")
    return with_schedule(cfg.task, str(cfg.observability), g.levels, g.block), int(g.episodes)


def prepare(cfg: DictConfig, task: Task) -> Job:
    rule = rule_settings(cfg)
    spec = test_spec(cfg)
    parts = list(cfg.agent.parts)
    bad = [p for p in parts if p not in PARTS]
    require(not bad, "agent.parts", f"unknown part {bad[0] if bad else ''!r}; allowed: {list(PARTS)}")
    n_seeds = config_int(cfg, "agent.seeds")
    seeds = [int(cfg.seed) + k for k in range(n_seeds)]
    evolve_jobs = {}
    if "evolve" in parts:
        for k, s in enumerate(seeds):
            evolve_jobs["evolve" if k == 0 else f"evolve_s{s}"] = evolve.prepare(OmegaConf.merge(cfg, {"seed": s}), task)
        parts[parts.index("evolve"):parts.index("evolve") + 1] = list(evolve_jobs)
    profile = OmegaConf.select(cfg, "reproduction.profile")
    require("profile" not in parts, "agent.parts", "'profile' is added by itself when reproduction.profile names a reading; do not list it")
    profile_jobs = {}
    if profile is not None and evolve_jobs:
        pcfg = OmegaConf.merge(cfg, reading_overlay(str(profile), "reproduction.profile"))
        ptask = build_task(pcfg.task, str(pcfg.observability))  # a reading may change the task (onehot3: 3 actions)
        profile_jobs = {s: evolve.prepare(OmegaConf.merge(pcfg, {"seed": s}), ptask) for s in seeds}
        parts.insert(len(evolve_jobs) + parts.index(next(iter(evolve_jobs))), "profile")
    sarsa = {}
    for part in ("sarsa_full", "sarsa_partial", "sarsa_full_replacing"):
        if part in parts:
            obs = part.split("_")[1]
            settings = OmegaConf.to_container(cfg.sarsa[obs], resolve=True)
            if part == "sarsa_full_replacing":  # Sutton's replacing traces and no hash collisions
                settings["traces"], settings["index"] = "replacing", "exact"
            sarsa[part] = (build_task(cfg.task, obs), SarsaSettings.from_mapping(settings))
    if "generalisation" in parts:
        require("evolve" in parts, "agent.parts", "'generalisation' tests the evolved rule: list 'evolve' before it")
        gen_task, gen_episodes = generalisation_task(cfg)
    if "paper" in parts and task.name not in TABLE4:
        parts.remove("paper")
    keys = {}
    for part in parts:
        if part in evolve_jobs:
            s = seeds[list(evolve_jobs).index(part)]
            keys[part] = part_key(OmegaConf.merge(cfg, {"seed": s}), PART_NODES["evolve"], task)
        elif part == "profile":
            keys[part] = part_key(pcfg, PART_NODES["profile"], ptask, seeds=seeds)
        elif part in sarsa:
            obs = part.split("_")[1]
            keys[part] = part_key(cfg, PART_NODES["sarsa"] + (f"sarsa.{obs}",), sarsa[part][0], variant=part)
        elif part == "generalisation":
            keys[part] = part_key(cfg, PART_NODES["generalisation"], gen_task)
        else:
            keys[part] = part_key(cfg, PART_NODES[part], task if part == "paper" else None)

    def run(out: Path) -> Result:
        lines = []
        finished = {p for p in parts if (out / p / PART_TABLE.get(p, "online.parquet")).exists()}
        unstamped = [p for p in parts if p in finished and check_part(out / p, p, keys[p])]  # all checked before any runs
        for p in unstamped:
            stamp_part(out / p, keys[p])
        for part in parts:
            d = out / part
            t0 = time.perf_counter()
            done = part in finished  # a part whose table exists (made with these settings) is skipped
            if part in evolve_jobs:
                lines += evolve_jobs[part].run(d).lines if not done else [f"{part}: done earlier ({d})"]
            elif part == "profile":
                if not done:
                    frames = []
                    for s, job in profile_jobs.items():
                        sub = out / ".profile" / f"s{s}"  # hidden: the report reads profile/online.parquet only
                        sub.mkdir(parents=True, exist_ok=True)
                        lines += job.run(sub).lines
                        frames.append(read_table(sub / "online.parquet"))
                    df = pd.concat(frames, ignore_index=True)
                    df["agent"] = df["agent"].astype(str).map(PROFILE_AGENTS).astype("category")
                    df["reading"] = pd.Categorical([str(profile)] * len(df))
                    write_parquet(df, d / "online.parquet")
                df = read_table(d / "online.parquet")
                lines.append(summary_line(df, task.name, "rule_profile", spec.last, "rule_final")
                             + f"   (per-task profile: +reading={profile})")
            elif part == "paper":
                if not done:
                    df = run_test_phase(make_simulator(cfg, task, rule), paper_weights(task.name, rule), spec, "rule_paper", scratch=d / ".partial")
                    write_parquet(df, d / "online.parquet")
                    shutil.rmtree(d / ".partial", ignore_errors=True)
                df = read_table(d / "online.parquet")
                lines.append(summary_line(df, task.name, "rule_paper", spec.last, "rule_final"))
            elif part in sarsa:
                if not done:
                    t, s = sarsa[part]
                    write_parquet(sarsa_online(t, s, spec, int(cfg.agent.memory), part, scratch=d / ".partial"), d / "online.parquet")
                    shutil.rmtree(d / ".partial", ignore_errors=True)
                df = read_table(d / "online.parquet")
                lines.append(summary_line(df, task.name, part, spec.last, PAPER_COLUMN_FOR_AGENT.get(part, part)))
            elif part == "generalisation":
                if not done:
                    w = load_rule(str(out / "evolve" / "rule_final.json"), rule.form, rule.window,
                                  n_synapses=gen_task.n_synapses)
                    gspec = TestSpec(spec.trials, gen_episodes, gen_episodes, spec.seed, spec.progress, spec.run)
                    df = run_test_phase(make_simulator(cfg, gen_task, rule), w, gspec, "rule_final", scratch=d / ".partial")
                    df["p"] = gen_task.level_of_episode(gen_episodes)[df["episode"].to_numpy()]
                    write_parquet(df, d / "generalisation.parquet")
                    shutil.rmtree(d / ".partial", ignore_errors=True)
                lines.append(f"generalisation: {d / 'generalisation.parquet'}")
            elif part == "table1":
                if not done:
                    from plasticrl.sarsa import table1

                    budget = OmegaConf.to_container(cfg.agent.table1, resolve=True)
                    grid = int(budget.pop("grid"))
                    budget = {k: tuple(v) if isinstance(v, list) else v for k, v in budget.items()}
                    write_parquet(with_run(table1(budget, grid=grid, seed=spec.seed), spec.seed, spec.run), d / "table1.parquet")
                lines.append(f"table1: {d / 'table1.parquet'}")
            if not done:
                stamp_part(d, keys[part])
            wall = time.perf_counter() - t0
            log_part(out, task.name, part, not done, wall)
            lines.append(f"  ({part}: {wall:.1f} s)")
        return Result(out, lines)

    return Job("reproduce", task, run)
