"""`obbcpg export-ssp SCENARIO`: write a scenario as an SSP 1.0 package (.ssp)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..cosim import ssp
from ..cosim.scenario import FLAVOURS, load_scenario
from . import build_dir_option, command, file_argument, output_file


def _command(args: argparse.Namespace) -> int:
    out = output_file(args.out, "--out", "the .ssp file")
    scenario = load_scenario(args.scenario, fmus=args.fmus, build_missing=True)
    out = out or Path("results") / scenario.name / f"{scenario.name}.ssp"
    try:
        path = ssp.export_ssp(scenario, out)
    except RuntimeError as error:  # the schedule's SignalTable not built: no C compiler, a failed build
        print(f"obbcpg export-ssp: {scenario.path}: the schedule's SignalTable.fmu: {error}", file=sys.stderr)
        return 1
    print(f"SSP package: {path}")
    return 0


def register(subparsers) -> None:
    p = command(subparsers, "export-ssp", ssp.__doc__, _command)
    file_argument(p, "scenario", "scenario file (.toml)")
    p.add_argument("--out", type=Path, help="the .ssp to write (default results/<scenario>/<scenario>.ssp)")
    p.add_argument("--fmus", choices=FLAVOURS, help="package the FMUs of this flavour (python, native, native-fmi2, "
                   "native-fmi3; default: the scenario's fmus, else python); the schedule's SignalTable is built "
                   "in the same flavour")
    build_dir_option(p)
