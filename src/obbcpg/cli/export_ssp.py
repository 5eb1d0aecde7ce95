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
    print(f"SSP package: {path} ({scenario.start:g}..{scenario.stop:g} s, step {scenario.step:g} s)")
    print(_how_to_run(args.scenario, path, scenario.stop, scenario.step))
    return 0


def _how_to_run(scenario: Path, ssp: Path, stop: float, step: float) -> str:
    """The commands that run the package in fmpy and libcosim and check what they record."""
    rows = f"obbcpg.run_ssp({str(scenario)!r}, {str(ssp)!r})"
    return "\n".join((
        f"fmpy (its simulate_ssp reads neither the package's stop time nor its start values: a bare "
        f"simulate_ssp runs 0..1 s; obbcpg.run_ssp gives them, stop_time={stop:g}, step_size={step:g}):",
        f"  python -c \"import fmpy.util, obbcpg; fmpy.util.write_csv('fmpy.csv', {rows})\"",
        f"  obbcpg check {scenario} --result fmpy.csv --rows-after-step",
        "libcosim (pip install libcosimpy; the stop time and step from the scenario):",
        f"  python -m obbcpg.cosim.libcosim {scenario} libcosim.csv --ssp {ssp}",
        f"  obbcpg check {scenario} --result libcosim.csv"))


def register(subparsers) -> None:
    p = command(subparsers, "export-ssp", ssp.__doc__, _command)
    file_argument(p, "scenario", "scenario file (.toml)")
    p.add_argument("--out", type=Path, help="the .ssp to write (default results/<scenario>/<scenario>.ssp)")
    p.add_argument("--fmus", choices=FLAVOURS, help="package the FMUs of this flavour (python, native, native-fmi2, "
                   "native-fmi3; default: the scenario's fmus, else python); the schedule's SignalTable is built "
                   "in the same flavour")
    build_dir_option(p)
