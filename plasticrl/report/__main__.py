"""The report's one command line, ``python -m plasticrl.report``: nothing is simulated.

::

    python -m plasticrl.report DIR [OUT]                 redraw report.md, tables and figures from a run or sweep folder
    python -m plasticrl.report docs [--root R] [--check] redraw the docs' generated tables from docs/results/ (make report)
    python -m plasticrl.report study ROOT... [--out O] [--commands]
                                                         the study's study.md, cells.csv, readings.csv
    python -m plasticrl.report general DIR... --out O [--no-figures]
                                                         one transfer / general / leave-one-out report over several runs
    python -m plasticrl.report families ROOT [--out O] [--figure F.png]
                                                         the families grid's cells.csv, curves.csv, table and figure
    python -m plasticrl.report protocol ROOT|CELLS.csv [--add R ...] [--out O] [--seeds S]   issue 34's grid (selection x CoSyNe scheme): cells.csv, protocol.md
    python -m plasticrl.report continuous ROOT [--out O] issue 35's grid (rule kinds on continuous control): cells.csv, continuous.md

``redraw`` may be named too (``python -m plasticrl.report redraw DIR``). A bad folder is a one-line error
(exit 2).
"""

import argparse
import sys
from pathlib import Path

from plasticrl.errors import ConfigError

COMMANDS = ("redraw", "docs", "study", "general", "families", "protocol", "continuous")


def _redraw(args, argv) -> int:
    from plasticrl.report.callback import redraw_dir

    print(redraw_dir(args.root, args.out, meta={"command": "python -m plasticrl.report " + " ".join(argv)}))
    return 0


def _docs(args, argv) -> int:
    from plasticrl.report.docs import redraw

    changed = redraw(Path(args.root), args.check)
    for c in changed:
        print(("differs: " if args.check else "redrawn: ") + c)
    if not changed:
        print("every generated table matches its committed summary")
    return 1 if (args.check and changed) else 0


def _study(args, argv) -> int:
    from plasticrl.report.study import cell_command, write_study

    if args.commands:
        for root in args.roots:
            for online in sorted(Path(root).glob("*/*/s*/online.parquet")):
                d = online.parent
                print(f"{cell_command(d, d.parent.parent.name, d.parent.name, int(d.name[1:]))} "
                      f"evaluation.progress=false hydra.run.dir={d}")
        return 0
    print(write_study(args.roots, Path(args.out) if args.out else None))
    return 0


def _general(args, argv) -> int:
    from plasticrl.report.general import write_study_report

    print(write_study_report(args.dirs, args.out, figures=not args.no_figures))
    return 0


def _families(args, argv) -> int:
    import pandas as pd

    from plasticrl.report.families import families_table, figure, write_families

    root = Path(args.root)
    if (root / "cells.csv").exists() and not any(root.glob("*/*/*/s*")):
        cells, curves = pd.read_csv(root / "cells.csv"), pd.read_csv(root / "curves.csv")
    else:
        path = write_families(root, Path(args.out) if args.out else root)
        cells, curves = pd.read_csv(path), pd.read_csv(path.parent / "curves.csv")
        print(f"wrote {path} ({len(cells)} cells)")
    print(families_table(cells))
    if args.figure:
        print(f"wrote {figure(cells, curves, Path(args.figure))}")
    return 0


def _protocol(args, argv) -> int:
    from plasticrl.report.protocol import write_protocol

    print(f"wrote {write_protocol(Path(args.root), Path(args.out) if args.out else None, Path(args.seeds) if args.seeds else None, [Path(a) for a in args.add or ()])}")
    return 0


def _continuous(args, argv) -> int:
    from plasticrl.report.continuous import write_continuous

    print(f"wrote {write_continuous(Path(args.root), Path(args.out) if args.out else None, draw=not args.no_figures)}")
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m plasticrl.report", description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog="\n".join(__doc__.splitlines()[2:]))
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("redraw", help="report.md, tables and figures from parquet files")
    p.add_argument("root", help="a run or sweep folder (searched recursively for online/evolution/table1/generalisation parquet files)")
    p.add_argument("out", nargs="?", help="where to write report.md and the figures (default: root)")
    p.set_defaults(run=_redraw)
    p = sub.add_parser("docs", help="the docs' generated tables from the committed summaries")
    p.add_argument("--root", default=".", help="the checkout (holding docs/ and README.md)")
    p.add_argument("--check", action="store_true", help="only report blocks that differ from their summaries (exit 1)")
    p.set_defaults(run=_docs)
    p = sub.add_parser("study", help="the study's tables from its run folders")
    p.add_argument("roots", nargs="+", help="study folders (<task>/<reading>/s<seed>/ cells), e.g. outputs/study")
    p.add_argument("--out", help="where to write study.md, cells.csv, readings.csv (default: the first folder)")
    p.add_argument("--commands", action="store_true",
                   help="print each finished cell's command with its folder instead (rerunning them re-tests a cell "
                        "whose run id is stale and skips the others)")
    p.set_defaults(run=_study)
    p = sub.add_parser("general", help="one report over transfer, general and leave-one-out runs")
    p.add_argument("dirs", nargs="+", help="run folders (searched for transfer.parquet and general.parquet)")
    p.add_argument("--out", required=True, help="folder for report.md, the heatmap and the CSV summaries")
    p.add_argument("--no-figures", action="store_true", help="leave the heatmap out")
    p.set_defaults(run=_general)
    p = sub.add_parser("families", help="the families grid's tables (rule form x optimiser x task x seed)")
    p.add_argument("root", help="the sweep folder (outputs/families), or a folder holding cells.csv and curves.csv")
    p.add_argument("--out", help="where cells.csv, curves.csv go (default: ROOT)")
    p.add_argument("--figure", help="also draw the figure to this path (PNG)")
    p.set_defaults(run=_families)
    p = sub.add_parser("protocol", help="issue 34's grid: the final rule's selection x the CoSyNe scheme")
    p.add_argument("root", help="the grid's folder (<task>/<scheme>_<select>/s<seed>/ run folders)")
    p.add_argument("--out", help="where cells.csv and protocol.md go (default: ROOT)")
    p.add_argument("--seeds", help="a table2_seeds.csv: the baseline's cells on tasks the grid did not run it on")
    p.add_argument("--add", action="append", metavar="R", help="a folder of runs made later (the same layout): its cells "
                                                               "join ROOT's, a cell and seed already there replaced")
    p.set_defaults(run=_protocol)
    p = sub.add_parser("continuous", help="issue 35's grid: rule kinds on continuous control, training and changed bodies")
    p.add_argument("root", help="the grid's folder (<env>/<rule>/s<seed>/ run folders, each with its ood/ test)")
    p.add_argument("--out", help="where cells.csv, curves.csv, continuous.md and lifetime.png go (default: ROOT)")
    p.add_argument("--no-figures", action="store_true", help="leave the figure out")
    p.set_defaults(run=_continuous)
    return ap


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    given = argv
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv = ["redraw", *argv]  # python -m plasticrl.report DIR [OUT]
    args = parser().parse_args(argv)
    try:
        return args.run(args, given)
    except ConfigError as err:
        print(f"plasticrl: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
