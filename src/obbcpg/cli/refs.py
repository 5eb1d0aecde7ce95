"""`obbcpg refs --update SCENARIO ...` / `obbcpg refs --fmu-sets`: write reference traces.

A scenario's reference traces are what `obbcpg check` compares a run with. They are made
without any FMU or FMI tool: the CPG by its exact (rational) equations, the legs and the
MuJoCo body by their own models stepped as the scenario's timing says (one communication
step after another, the schedule in force from its time). A coupled scenario gets one
reference for each way a fixed-step master may pass values between the FMUs (Gauss-Seidel,
Jacobi with or without the initial exchange); a run matching any one passes.

Write them after making or editing a scenario: `obbcpg refs --update scenarios/NAME.toml`
writes NAME_ref.csv (and NAME_<semantics>_ref.csv), NAME_ref.opt and NAME_in.csv beside it.
An FMU the scenario names by model that is not built yet is built first. docs/conformance.md
tells how the references are made and how a run is judged.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..conformance import fmusets, reference
from ..cosim.scenario import load_scenario
from ..paths import scenario_folder
from . import build_dir_option, command, output_folder


def _report(paths) -> None:
    for written in paths:
        if written.exists():
            rows = len(written.read_text().splitlines()) - (written.suffix == ".csv")
            print(f"wrote {written} ({written.stat().st_size} bytes, {rows} {'rows' if written.suffix == '.csv' else 'lines'})")
        else:
            print(f"removed {written} (the scenario no longer needs it)")


def _command(args: argparse.Namespace) -> int:
    if args.fmu_sets:
        if args.scenarios or args.out is not None:
            raise ValueError("--fmu-sets writes scenarios/fmus/ from the scenarios beside it; give no SCENARIO or --out")
        _report(fmusets.write_fmu_sets(scenario_folder(), build_missing=True))
        return 0
    if not args.scenarios:
        raise ValueError("give SCENARIO files, or --fmu-sets")
    if not args.update and args.out is None:
        raise ValueError("give --update (write beside each scenario) or --out DIR")
    for path in args.scenarios:
        _report(reference.write_references(load_scenario(path, build_missing=True), output_folder(args.out, "--out")))
    return 0


def register(subparsers) -> None:
    p = command(subparsers, "refs", __doc__, _command)
    p.add_argument("scenarios", type=Path, nargs="*", metavar="SCENARIO", help="scenario file(s) (.toml)")
    p.add_argument("--update", action="store_true", help="write NAME_ref.csv (and NAME_<semantics>_ref.csv), NAME_ref.opt, NAME_in.csv beside each scenario")
    p.add_argument("--out", type=Path, metavar="DIR", help="write them into DIR instead")
    p.add_argument("--fmu-sets", action="store_true",
                   help="write the per-FMU Cross-Check sets scenarios/fmus/<CASE>/ (each FMU alone) and their references "
                        "(scenarios/ of the current directory if it has one, else the package's)")
    build_dir_option(p)
