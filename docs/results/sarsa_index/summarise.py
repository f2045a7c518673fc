"""Summarise outputs/sarsa_index/* (commands.sh) into docs/results/sarsa_index/summary.csv.

Per run: the Table 2 value (mean over 30 trials of the last-200 mean), the standard deviation and the
standard error of the 30 per-trial means, and when the trials settle: a trial's settle episode is the
first episode from which every later return lies within 2% of its last-200 mean; the median over trials.
"""
from pathlib import Path

import numpy as np
import pandas as pd

root = Path(__file__).resolve().parents[3]
rows = []
for d in sorted((root / "outputs" / "sarsa_index").glob("*_s?")):
    if not (d / "online.parquet").exists():
        continue
    traces, index, seed = d.name.split("_")
    df = pd.read_parquet(d / "online.parquet").sort_values(["trial", "episode"])
    R = np.stack([g["return"].to_numpy() for _, g in df.groupby("trial")])
    means = R[:, -200:].mean(axis=1)
    settle = []
    for r, m in zip(R, means):
        off = np.abs(r - m) > 0.02 * abs(m)
        settle.append(int(np.nonzero(off)[0].max()) + 1 if off.any() else 0)
    rows.append({"traces": traces, "index": index, "seed": int(seed[1:]), "trials": len(R), "episodes": R.shape[1],
                 "mean": round(float(means.mean()), 2), "sd_trials": round(float(means.std(ddof=1)), 2),
                 "se": round(float(means.std(ddof=1) / np.sqrt(len(R))), 2),
                 "settle_median": float(np.median(settle)), "settle_max": int(max(settle)),
                 "command": f"plasticrl agent=sarsa task=mountain_car observability=full sarsa.full.traces={traces} "
                            f"sarsa.full.index={index} seed={seed[1:]}"})
out = pd.DataFrame(rows)
out.to_csv(Path(__file__).with_name("summary.csv"), index=False)
print(out.drop(columns="command").to_string(index=False))
