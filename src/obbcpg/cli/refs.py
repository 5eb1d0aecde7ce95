"""`obbcpg refs --update SCENARIO ...`: regenerate reference traces (maintainers)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..conformance import reference
from ..cosim.scenario import load_scenario
from . import command


def _command(args: argparse.Namespace) -> int:
    if not args.update and args.out is None:
        raise ValueError("give --update (write beside each scenario) or --out DIR")
    for path in args.scenarios:
        scenario = load_scenario(path)
        for written in reference.write_references(scenario, args.out):
            if written.exists():
                rows = len(written.read_text().splitlines()) - (written.suffix == ".csv")
                print(f"wrote {written} ({written.stat().st_size} bytes, {rows} {'rows' if written.suffix == '.csv' else 'lines'})")
            else:
                print(f"removed {written} (the scenario has no schedule)")
    return 0


def register(subparsers) -> None:
    p = command(subparsers, "refs", "write a scenario's reference traces (exact core and leg model, no FMI)",
                reference.__doc__, _command)
    p.add_argument("scenarios", type=Path, nargs="+", metavar="SCENARIO", help="scenario file(s) (.toml)")
    p.add_argument("--update", action="store_true", help="write NAME_ref.csv, NAME_ref.opt, NAME_in.csv beside each scenario")
    p.add_argument("--out", type=Path, metavar="DIR", help="write them into DIR instead")
