"""Fold the cells of a study folder's cells.csv into the committed docs/results/study/cells.csv.

    .venv/bin/python -m plasticrl.report study outputs/study          # writes outputs/study/cells.csv
    .venv/bin/python docs/results/study/merge.py outputs/study/cells.csv

A cell is keyed by (task, reading, scale, seed): a new cell is appended, one already there is replaced. The
reading ``default`` is recorded as ``input_major``, the study's name for the uniform default (the same config and
run id). Then ``python -m plasticrl.report docs`` redraws the tables that quote them.
"""

import sys
from pathlib import Path

import pandas as pd

KEY = ["task", "reading", "scale", "seed"]
COMMITTED = Path(__file__).resolve().parent / "cells.csv"


def merge(new_csv: str, committed: Path = COMMITTED) -> pd.DataFrame:
    text = dict(dtype=str, keep_default_na=False)  # every field as written: no int column turns float on a gap
    old = pd.read_csv(committed, **text)
    new = pd.read_csv(new_csv, **text).replace({"reading": {"default": "input_major"}})
    new = new[old.columns]
    keep = ~old.set_index(KEY).index.isin(new.set_index(KEY).index)
    out = pd.concat([old[keep], new], ignore_index=True)
    tmp = committed.with_suffix(".csv.tmp")
    out.to_csv(tmp, index=False)
    tmp.replace(committed)
    return out


if __name__ == "__main__":
    for path in sys.argv[1:]:
        print(f"{path}: {len(merge(path))} cells in {COMMITTED}")
