"""Collect the sync experiment's runs (outputs/sync/<task>/<reading>/) into summary.json and summary.csv here.

    .venv/bin/python docs/results/sync/summarise.py [TIMES_DIR]

TIMES_DIR holds ``<task>.<reading>.time`` (``/usr/bin/time -f "TIME wall=%e user=%U sys=%S"``) and
``<task>.<reading>.cmd`` (the exact command) of each run; without it wall/CPU times are left empty.
Test figures: the mean over RL trials of each trial's mean return over the last ``evaluation.last``
episodes (Table 2's statistic), for the best rule of generation 0 and the best rule found.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[3]
HERE = Path(__file__).resolve().parent
TASKS = ("mountain_car", "acrobot", "cart_pole", "ns_mountain_car")
READINGS = ("async", "async_same", "sync", "sync_norecur", "sync_fit3")
SWITCHES = {
    "async": "the paper's: rule.update=async rule.state_reset=step policy.output=tanh",
    "async_same": "rule.update=async rule.state_reset=episode policy.output=onehot",
    "sync": "rule.update=sync rule.state_reset=episode policy.output=onehot",
    "sync_norecur": "rule.update=sync rule.state_reset=synapse policy.output=onehot (no recurrent connection)",
    "sync_fit3": "rule.update=sync rule.state_reset=episode policy.output=onehot task.fitness.trials=3 (fitness over 3 RL trials)",
}


def _times(times_dir: Path | None, task: str, reading: str) -> dict:
    out = {"command": None, "wall_s": None, "cpu_s": None}
    if times_dir is None:
        return out
    cmd, tim = times_dir / f"{task}.{reading}.cmd", times_dir / f"{task}.{reading}.time"
    if cmd.exists():
        out["command"] = cmd.read_text().strip()
    if tim.exists():
        line = [ln for ln in tim.read_text().splitlines() if ln.startswith("TIME")][-1]
        f = dict(kv.split("=") for kv in line.split()[1:])
        out["wall_s"], out["cpu_s"] = float(f["wall"]), round(float(f["user"]) + float(f["sys"]), 2)
    return out


def summarise(run: Path, task: str, reading: str, times_dir: Path | None) -> dict:
    from omegaconf import OmegaConf

    from plasticrl.analysis.paper import TABLE2

    cfg = OmegaConf.load(run / ".hydra" / "config.yaml")
    last = int(min(cfg.evaluation.last, cfg.evaluation.episodes))
    online = pd.read_parquet(run / "online.parquet")
    evo = pd.read_parquet(run / "evolution.parquet")
    rec = {"task": task, "reading": reading, "switches": SWITCHES[reading], **_times(times_dir, task, reading),
           "evolution_trials": int(cfg.evolution.trials), "generations": int(cfg.evolution.generations),
           "population": int(cfg.optimizer.population), "max_steps": int(cfg.task.max_steps),
           "test_trials": int(cfg.evaluation.trials), "test_episodes": int(cfg.evaluation.episodes), "test_last": last,
           "fitness_gen0": float(evo[evo.generation == 0].best.max()), "fitness_found": float(evo.best_ever.max())}
    for label in ("rule_gen0", "rule_final"):
        df = online[online.agent == label].sort_values(["trial", "episode"])
        R = df["return"].to_numpy().reshape(df.trial.nunique(), -1)
        per = R[:, -last:].mean(axis=1)
        rec[f"test_{label}"] = round(float(per.mean()), 2)
        rec[f"test_{label}_trials"] = [round(float(v), 1) for v in per]
        rec[f"paper_{label}"] = TABLE2[task][label]
    for label in ("rule_gen0", "rule_final"):
        rule = json.loads((run / f"{label}.json").read_text())
        rec[f"{label}_weights"] = [round(float(v), 4) for v in rule["weights"]]
    return rec


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    times_dir = Path(argv[0]) if argv else None
    sys.path.insert(0, str(ROOT))
    recs = []
    for task in TASKS:
        for reading in READINGS:
            run = ROOT / "outputs" / "sync" / task / reading
            if (run / "online.parquet").exists():
                recs.append(summarise(run, task, reading, times_dir))
    (HERE / "summary.json").write_text(json.dumps(recs, indent=1) + "\n")
    cols = ["task", "reading", "evolution_trials", "generations", "population", "max_steps", "test_trials", "test_episodes",
            "test_last", "fitness_gen0", "fitness_found", "test_rule_gen0", "test_rule_final", "paper_rule_gen0",
            "paper_rule_final", "wall_s", "cpu_s", "command"]
    with open(HERE / "summary.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(recs)
    cpu = sum(r["cpu_s"] or 0 for r in recs)
    print(f"{len(recs)} runs, {cpu / 60:.1f} CPU-minutes; wrote {HERE / 'summary.json'}, {HERE / 'summary.csv'}")
    for r in recs:
        print(f"{r['task']:16s} {r['reading']:13s} fit {r['fitness_gen0']:9.1f} / {r['fitness_found']:9.1f}   "
              f"test {r['test_rule_gen0']:9.1f} / {r['test_rule_final']:9.1f}   paper {r['paper_rule_gen0']} / {r['paper_rule_final']}"
              f"   cpu {r['cpu_s']}")
    return 0


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    raise SystemExit(main())
