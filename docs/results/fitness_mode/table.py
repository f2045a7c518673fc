"""The Markdown table of docs/semantics.md's fitness-mode experiment, from summary.csv (run summarise.py first)."""

from pathlib import Path

import pandas as pd

df = pd.read_csv(Path(__file__).with_name("summary.csv"))
lines = ["| task | fitness | seeds | test, per seed (30 x 1000, last 200) | median [min, max] | training fitness - test, per seed |",
         "| --- | --- | --- | --- | --- | --- |"]
for (task, mode), g in df.groupby(["task", "mode"], sort=False):
    g = g.sort_values("seed")
    per = " / ".join(f"{v:.1f}" for v in g["test_final"])
    gaps = " / ".join(f"{v:.1f}" for v in g["gap"])
    lines.append(f"| {task} | {mode} | {', '.join(map(str, g['seed']))} | {per} | {g['test_final'].median():.1f} "
                 f"[{g['test_final'].min():.1f}, {g['test_final'].max():.1f}] | {gaps} |")
print("\n".join(lines))
