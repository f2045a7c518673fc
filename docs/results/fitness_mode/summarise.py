"""One row per run of commands.sh: training fitness of rule_final, its test result (30 x 1000, last 200),
Gen 0's test result, the tested rules' branches, wall time. Writes summary.csv beside this file."""

import json
import re
from pathlib import Path

import pandas as pd

from plasticrl.analysis.stats import per_trial_means

ROOT = Path(__file__).resolve().parents[3] / "outputs" / "experiments" / "fitness_mode"
rows = []
for run in sorted(p for p in ROOT.iterdir() if p.is_dir() and (p / "online.parquet").exists()):
    task, mode, seed = re.fullmatch(r"(.+)_(sampled|expected)_s(\d+)", run.name).groups()
    online = pd.read_parquet(run / "online.parquet")
    means = per_trial_means(online, last=200).groupby("agent", observed=True)["mean_return"]
    rule = json.loads((run / "rule_final.json").read_text())
    log = (run.parent / f"{run.name}.log").read_text()
    branches = re.findall(r"(rule_gen0|rule_final) on .*\[(\d+) branch", log)
    evo = pd.read_parquet(run / "evolution.parquet")
    rows.append(dict(task=task, mode=mode, seed=int(seed), train_fitness=rule["fitness"],
                     test_final=means.mean()["rule_final"], test_gen0=means.mean()["rule_gen0"],
                     test_final_min_trial=means.min()["rule_final"], test_final_max_trial=means.max()["rule_final"],
                     gap=rule["fitness"] - means.mean()["rule_final"],
                     branches_final=int(dict(branches).get("rule_final", 0)), branches_mean_training=float(evo["branches_mean"].mean()),
                     capped_evaluations=int(evo["branches_capped"].sum()),
                     wall_s=float((run.parent / f"{run.name}.time").read_text().split()[-1])))
out = pd.DataFrame(rows).sort_values(["task", "mode", "seed"])
out.to_csv(Path(__file__).with_name("summary.csv"), index=False, float_format="%.2f")
print(out.to_string(index=False))
if len(out):
    agg = out.groupby(["task", "mode"])["test_final"].agg(["median", "min", "max", "count"])
    print(agg.to_string())
