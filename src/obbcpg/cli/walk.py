"""`obbcpg walk`: the hexapod CPG's gait presets walking the leg model (docs/legs.md).

Runs each preset through the network core, drives the leg model with its flexor and
extensor outputs (no co-simulation), prints duty factor, mean body speed and the static
stability margin (least, mean, time unstable) per gait,
and writes a figure: gait diagrams, the L1 hip angle and the body position.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..analysis.walking import walk
from ..core.legs import load_leg_params
from ..core.network import load
from ..paths import LEG_PARAMS
from . import command, network_option, output_file, require, shown


def _command(args: argparse.Namespace) -> int:
    require("plot", "the figure")
    from ..plot.walk import plot_walks

    net = load(args.model)
    params = load_leg_params(args.legs)
    walks = [walk(gait, args.update_period, args.updates, params, net) for gait in args.gaits]
    print(f"{net.name} ({shown(args.model)}) walking legs of {shown(args.legs)}: {args.updates} updates of "
          f"{args.update_period:g} s; means over the second half")
    print(f"{'gait':<10} {'duty factor':>11} {'speed (m/s)':>12} {'min margin (mm)':>16} {'mean margin (mm)':>17} "
          f"{'unstable (s)':>12}")
    for w in walks:
        least, mean, unstable = w.margins()
        print(f"{w.gait:<10} {w.duty_factor():>11.4f} {w.mean_velocity():>12.5f} {least * 1000:>16.3f} "
              f"{mean * 1000:>17.3f} {unstable:>12g}")
    out = output_file(args.out, "--out", "the PNG file") or Path("results") / f"walk_{net.name}.png"
    print(f"figure: {plot_walks(walks, out)}")
    return 0


def register(subparsers) -> None:
    p = network_option(command(subparsers, "walk", __doc__, _command))
    p.add_argument("gaits", nargs="*", default=["wave", "tetrapod", "tripod"], metavar="PRESET",
                   help="network presets to walk (default: wave tetrapod tripod)")
    p.add_argument("--legs", type=Path, default=LEG_PARAMS,
                   help="leg parameter file (default: the package's models/legs.toml)")
    p.add_argument("--update-period", type=float, default=0.1, help="seconds per CPG update (default %(default)s)")
    p.add_argument("--updates", type=int, default=120, help="CPG updates to run (default %(default)s)")
    p.add_argument("--out", type=Path, help="figure PNG (default results/walk_<model>.png)")
