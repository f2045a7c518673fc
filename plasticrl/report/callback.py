"""The report after a reproduction sweep: a Hydra callback, and the schedules read back from run folders."""

import time
from pathlib import Path

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf


def schedules(root: Path):
    """Per-episode difficulty of the NS task's test run (Figure 2A) and of its generalisation run (2B).

    Read from the ``.hydra/config.yaml`` that the NS job left under ``root``, so a redraw needs no
    simulation and no config composition. ``(None, None)`` when there is no NS job.
    """
    from plasticrl.kernels.envs import build_task, with_schedule

    for path in sorted(Path(root).rglob(".hydra/config.yaml")):
        cfg = OmegaConf.load(path)
        if OmegaConf.select(cfg, "task.name") == "ns_mountain_car":
            ns = build_task(cfg.task, str(cfg.observability))
            n = int(cfg.evaluation.episodes)
            p_gen = None
            g = OmegaConf.select(cfg, "reproduction.generalisation")
            if g is not None:
                p_gen = with_schedule(cfg.task, str(cfg.observability), g.levels, g.block).level_of_episode(int(g.episodes))
            return ns.level_of_episode(n), p_gen
    return None, None


def redraw_dir(root: Path, out: Path | None = None, meta: dict | None = None) -> Path:
    """Rebuild report.md, the tables and the figures from the parquet files under ``root``."""
    from plasticrl.report import redraw

    p_ns, p_gen = schedules(root)
    return redraw(Path(root), Path(out or root), p_schedule=p_ns, gen_schedule=p_gen, meta=meta)


class ReportCallback(Callback):
    """``on_multirun_end``: the report over the sweep directory (``hydra.sweep.dir``)."""

    def on_multirun_start(self, config: DictConfig, **kwargs) -> None:
        self.t0 = time.perf_counter()

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        quick = config.get("budget") == "quick"
        meta = {
            "budget": str(config.get("budget", "custom")),
            "command": "plasticrl +experiment=" + ("reproduce_quick" if quick else "reproduce"),
            "evolution": "per task: reproduction.quick.evolution_trials trials x reproduction.quick.generations generations" if quick
            else "10 trials x 100 generations (Section 3.5)",
            "testing": "per task: reproduction.quick.test_trials trials; cart pole capped at reproduction.quick.max_steps steps" if quick
            else "30 trials x 1000 episodes (3000 for NS mountain car)",
            "seed": int(config.seed),
            "seeds of the evolved cells": f"{int(config.agent.seeds)} (seed, seed + 1, ...): Table 2 gives median [min, max] over them",
            "wall_s": round(time.perf_counter() - getattr(self, "t0", time.perf_counter()), 1),
        }
        print(f"report: {redraw_dir(Path(config.hydra.sweep.dir), meta=meta)}")
