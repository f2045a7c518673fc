"""The pieces every report shares: the relative gap to the paper, the header, and the atomic write.

* :func:`gap`: ``(ours - paper) / |paper|``, one definition for Table 2's ``gap`` column, the study's
  readings table and the per-task summaries (they show it signed or as a size);
* :func:`header`: the title, the time of writing and the "Budget and run time" section of a report;
* :func:`write_markdown`, :func:`write_csv`: a report's lines or a summary table onto disk atomically
  (:func:`plasticrl.runtime.io.atomic_write`: a temporary file renamed into place, so an interrupted write leaves the
  earlier file); the figures (``figures.save_figure``) and parquet tables are written the same way.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path

from plasticrl.runtime.io import atomic_write, write_text

__all__ = ["duration", "flatten", "gap", "header", "write_csv", "write_markdown"]


def gap(ours: float, paper_value: float) -> float:
    """The relative gap ``(ours - paper) / |paper|`` (positive: above the paper). NaN where either is NaN
    (no published value, or no result); against a published 0: 0 when ours is 0 too, else +-inf."""
    ours, ref = float(ours), float(paper_value)
    if math.isnan(ours) or math.isnan(ref):
        return math.nan
    if ref == 0.0:
        return 0.0 if ours == 0.0 else math.copysign(math.inf, ours)
    return (ours - ref) / abs(ref)


def flatten(meta: Mapping, prefix: str = "") -> dict[str, object]:
    """Nested metadata as ``{"a.b": value}``."""
    flat: dict[str, object] = {}
    for key, value in meta.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def duration(seconds: float) -> str:
    seconds = float(seconds)
    if seconds < 120:
        return f"{seconds:.1f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.2f} h"


def header(title: str, meta: Mapping | None) -> list[str]:
    """A report's first lines: ``# title``, when it was written, and ``## Budget and run time`` listing
    ``meta`` (nested keys dotted; a ``wall_s`` number also as a duration)."""
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")
    flat = flatten(dict(meta or {}))
    lines = [f"# {title}", "", f"Generated {now}.", "", "## Budget and run time", ""]
    lines += [f"- `{k}`: {json.dumps(v, default=str) if isinstance(v, list) else v}" for k, v in flat.items()] \
        or ["- (no run metadata given)"]
    if isinstance(flat.get("wall_s"), (int, float)):
        lines.append(f"- total wall time: {duration(flat['wall_s'])}")
    return lines + [""]


def write_markdown(path, lines: Iterable[str]) -> Path:
    """``lines`` joined by newlines into ``path``, atomically."""
    return write_text(Path(path), "\n".join(lines))


def write_csv(df, path, **kwargs) -> Path:
    """``df.to_csv(path, **kwargs)``, atomically."""
    return atomic_write(Path(path), lambda tmp: df.to_csv(tmp, **kwargs))
