"""One row per run of commands.sh: the env, training fitness of rule_gen0 / rule_final, both rules' test results
(10 trials x 30 episodes: mean over trials of the mean return of the last 10 episodes, and the first episode's
mean), the training wall time, and the whole run's wall time. Writes summary.csv beside this file."""

import json
import re
from pathlib import Path

import pandas as pd

from plasticrl.analysis.stats import per_trial_means

ROOT = Path(__file__).resolve().parents[3] / "outputs" / "gym"
rows = []
for run in sorted(p for p in ROOT.iterdir() if p.is_dir() and (p / "online.parquet").exists()):
    online = pd.read_parquet(run / "online.parquet")
    means = per_trial_means(online, last=10).groupby("agent", observed=True)["mean_return"]
    first = online[online["episode"] == 0].groupby("agent", observed=True)["return"].mean()
    gen0, final = (json.loads((run / f"{r}.json").read_text()) for r in ("rule_gen0", "rule_final"))
    log = (run.parent / f"{run.name}.log").read_text()
    train = re.search(r"training wall time ([\d.]+) s", log)
    timef = run.parent / f"{run.name}.time"
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", log)
    if timef.exists():
        wall_s = float(timef.read_text().split()[-1])
    elif wall:
        parts = [float(x) for x in wall.group(1).split(":")]
        wall_s = sum(x * 60 ** i for i, x in enumerate(reversed(parts)))
    else:
        wall_s = float("nan")
    evo = pd.read_parquet(run / "evolution.parquet")
    rows.append(dict(run=run.name, env=str(online["task"].iloc[0]), generations=int(evo["generation"].max()) + 1,
                     population=int(evo["evaluations"].iloc[0]), train_gen0=gen0["fitness"], train_final=final["fitness"],
                     test_gen0=means.mean()["rule_gen0"], test_final=means.mean()["rule_final"],
                     test_final_min_trial=means.min()["rule_final"], test_final_max_trial=means.max()["rule_final"],
                     first_episode_final=first["rule_final"], test_steps=int(online["steps"].sum()),
                     train_s=float(train.group(1)) if train else float("nan"), wall_s=wall_s))
out = pd.DataFrame(rows)
out.to_csv(Path(__file__).with_name("summary.csv"), index=False, float_format="%.2f")
print(out.to_string(index=False))
cols = ["run", "env", "generations", "population", "train_gen0", "train_final", "test_gen0", "test_final", "test_final_min_trial",
        "test_final_max_trial", "first_episode_final", "train_s", "wall_s"]
print()  # the Markdown table of docs/gym.md
print("| " + " | ".join(cols) + " |")
print("|" + "|".join("---" if c in ("run", "env") else "---:" for c in cols) + "|")
for _, r in out[cols].iterrows():
    print("| " + " | ".join(f"{v:.1f}" if isinstance(v, float) else str(v) for v in r) + " |")
