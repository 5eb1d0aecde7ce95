"""`obbcpg build [FMU ...] [--force]`: build the FMUs of fmu_src/ into build/."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..fmi import build
from ..fmi.catalog import discover
from ..paths import BUILD
from . import command


def _command(args: argparse.Namespace) -> int:
    for path, built in build.build(args.fmus, Path(args.dest), args.force):
        print(f"{'built' if built else 'up to date'} {path}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = command(sub, "build", "build the FMUs into build/", build.__doc__, _command)
    p.add_argument("fmus", nargs="*", metavar="FMU", help=f"which ({', '.join(discover())}); default all")
    p.add_argument("--dest", default=str(BUILD), help="output folder (default: build/ of the repository)")
    p.add_argument("--force", action="store_true", help="rebuild even the FMUs that are up to date")
