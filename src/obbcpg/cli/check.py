"""`obbcpg check [SCENARIO ...] [--result FILE]`: compare runs with the reference traces."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..conformance import check
from ..cosim.scenario import FLAVOURS
from ..paths import SCENARIOS
from . import command


def _command(args: argparse.Namespace) -> int:
    scenarios = args.scenarios or sorted(SCENARIOS.glob("*.toml"))
    if not scenarios:
        raise ValueError(f"{SCENARIOS}: no scenario files")
    if args.result is not None and len(scenarios) != 1:
        raise ValueError(f"--result {args.result}: give exactly one scenario to check it against")
    if (args.map or args.instance or args.rows_after_step) and args.result is None:
        raise ValueError("--map, --instance and --rows-after-step describe a --result file; give --result FILE")
    rename = check.column_mapping(args.map or [])
    passed = []
    for scenario in scenarios:
        report = check.check_scenario(Path(scenario), args.result, rename, args.instance, args.rows_after_step,
                                      fmus=args.fmus)
        print(report.text())
        passed.append(report.passed)
    if len(passed) > 1:
        print(f"{sum(passed)} of {len(passed)} scenarios pass")
    return 0 if all(passed) else 1


def register(subparsers) -> None:
    p = command(subparsers, "check", "compare a run (through the FMUs, or --result FILE) with the reference traces",
                check.__doc__, _command)
    p.add_argument("scenarios", type=Path, nargs="*", metavar="SCENARIO",
                   help=f"scenario file(s) (.toml); default: every scenario in {SCENARIOS}")
    p.add_argument("--result", type=Path, metavar="FILE",
                   help="a CSV another tool wrote (time first, a header of names) instead of running the FMUs")
    p.add_argument("--map", action="append", metavar="COLUMN=SIGNAL",
                   help="read the result's column COLUMN as reference signal SIGNAL (repeatable)")
    p.add_argument("--fmus", choices=FLAVOURS, help="run the FMUs of this flavour (python, native, native-fmi2, "
                   "native-fmi3; default: the scenario's fmus, else python)")
    p.add_argument("--instance", metavar="NAME", help="prefix NAME. to the result's names that have no instance")
    p.add_argument("--rows-after-step", action="store_true",
                   help="the result's row labelled t holds the values after the step from t (fmpy's simulate_ssp): "
                        "relabel each to t + step and judge from StartTime + StepSize")
