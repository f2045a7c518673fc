"""Report layer: Tables 1–2, Figures 1–2 and a Markdown report from the engine's parquet tables.

* :mod:`.paper`   — the paper's published numbers (Tables 1 and 2, windows);
* :mod:`.tables`  — :func:`per_trial_means`, :func:`table2`, :func:`table1_view`, :func:`to_markdown`;
* :mod:`.figures` — :func:`figure1`, :func:`figure2a`, :func:`figure2b` (PNG, fixed size);
* :mod:`.report`  — :func:`write_report` and :func:`redraw` (report from parquet files on disk).
"""

from plasticrl.report.figures import figure1, figure2a, figure2b
from plasticrl.report.report import redraw, write_report
from plasticrl.analysis.stats import per_trial_means
from plasticrl.report.tables import table1_view, table2, to_markdown

__all__ = [
    "figure1",
    "figure2a",
    "figure2b",
    "per_trial_means",
    "redraw",
    "table1_view",
    "table2",
    "to_markdown",
    "write_report",
]
