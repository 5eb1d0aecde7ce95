"""`obbcpg gait`: run a legged CPG network from a preset through a transition schedule,
print the gait metrics per segment and write the gait diagram (paper Section III.C).

A transition `K:F/E` sets every flexor's reversibility to F and every extensor's to E
from update K on (eq. 3 applied to whole groups); `K:group=r[,group=r]` changes only
the groups named.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..analysis.gait import format_table
from ..analysis.gaitrun import run_gait
from ..core.network import load
from ..core.simulate import DeadlockError
from . import command, network_option, output_file, require, shown


def _command(args: argparse.Namespace) -> int:
    require("plot", "the gait diagram")
    from ..plot.gait import run_diagram

    net = load(args.model)
    try:
        run = run_gait(net, args.preset, args.at, args.updates, args.exact)
    except DeadlockError as error:
        print(f"obbcpg gait: {args.model}, preset {args.preset}: {error}", file=sys.stderr)
        return 1
    print(f"{net.name} ({shown(args.model)}), preset {args.preset}, {args.updates} updates, "
          f"{'exact' if args.exact else 'float'} arithmetic (update 0 is the start state); phases and the swing "
          f"groups' order from {net.reference_leg}")
    print(format_table(run.segments))
    out = output_file(args.out, "--out", "the PNG file") or Path("results") / f"gait_{net.name}_{args.preset}.png"
    print(f"gait diagram: {run_diagram(run, out)}")
    return 0


def register(subparsers) -> None:
    p = command(subparsers, "gait", __doc__, _command)
    network_option(p)
    p.add_argument("--preset", default="wave", help="initial-state preset (default %(default)s)")
    p.add_argument("--at", action="append", default=[], metavar="K:F/E",
                   help="transition at update K to flexor/extensor reversibilities F/E (repeatable)")
    p.add_argument("--updates", type=int, default=240, help="updates to run (default %(default)s)")
    p.add_argument("--exact", action="store_true", help="exact rational arithmetic (default: float64)")
    p.add_argument("--out", type=Path, help="gait diagram PNG (default results/gait_<model>_<preset>.png)")
