"""``python -m plasticrl.zoo list`` / ``publish RUNS [--into DIR]`` (see :mod:`plasticrl.zoo`)."""

import argparse
import sys
from pathlib import Path

from plasticrl.errors import ConfigError
from plasticrl.zoo import ZOO_DIR, listing, publish


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m plasticrl.zoo", description="published evolved rules")
    sub = ap.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="what is published (zoo:<task>/<reading>/s<seed>), one line a rule")
    p = sub.add_parser("publish", help="every evolved run under RUNS as a rule file")
    p.add_argument("runs", help="a run or sweep folder (outputs/reproduce/paper, a grid)")
    p.add_argument("--into", default=str(ZOO_DIR), help="where the rule files go (default: the package's zoo)")
    args = ap.parse_args(argv)
    try:
        if args.command == "list":
            table = listing()
            print(table.to_string(index=False) if len(table) else "no rule is published")
        else:
            if not Path(args.runs).is_dir():
                raise ConfigError("runs", f"{args.runs!r} is not a folder")
            written = publish(Path(args.runs), Path(args.into))
            print("\n".join(f"wrote {p}" for p in written) or f"no evolved run (rule_final.json beside online.parquet) under {args.runs}")
    except ConfigError as err:
        print(f"plasticrl: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
