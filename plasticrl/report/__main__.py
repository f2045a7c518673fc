"""``python -m plasticrl.report DIR [OUT]``: redraw report.md, tables and figures from parquet files (no simulation)."""

import argparse
import sys

from ..errors import ConfigError


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m plasticrl.report", description=__doc__)
    ap.add_argument("root", help="a run or sweep folder (searched recursively for online/evolution/table1/generalisation parquet files)")
    ap.add_argument("out", nargs="?", help="where to write report.md and the figures (default: root)")
    args = ap.parse_args(argv)
    from .callback import redraw_dir

    try:
        print(redraw_dir(args.root, args.out, meta={"command": "python -m plasticrl.report " + " ".join(argv or sys.argv[1:])}))
    except ConfigError as err:
        print(f"plasticrl: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
