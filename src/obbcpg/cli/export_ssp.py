"""`obbcpg export-ssp SCENARIO`: write a scenario as an SSP 1.0 package (.ssp)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..cosim import ssp
from ..cosim.scenario import load_scenario
from . import build_dir_option, command, file_argument


def _command(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    out = args.out or Path("results") / scenario.name / f"{scenario.name}.ssp"
    print(f"SSP package: {ssp.export_ssp(scenario, out)}")
    return 0


def register(subparsers) -> None:
    p = command(subparsers, "export-ssp", ssp.__doc__, _command)
    file_argument(p, "scenario", "scenario file (.toml)")
    p.add_argument("--out", type=Path, help="the .ssp to write (default results/<scenario>/<scenario>.ssp)")
    build_dir_option(p)
