"""`obbcpg check [SCENARIO ...] [--result FILE]`: does a run match the scenario's reference traces?

Runs each scenario through its FMUs (or reads --result, a CSV another FMI tool wrote) and
compares every recorded signal with the reference traces beside the scenario file
(NAME_ref.csv, NAME_ref.opt; one per coupling semantics for coupled scenarios). Prints a
line per scenario: which coupling semantics the run matches; for a failing scenario (and
for every scenario with -v) a verdict per signal before it. Exit 0 only when every signal
of one passes, 1 when a scenario fails. Without SCENARIO: every scenario in
scenarios/ of the current directory (a folder of `obbcpg init`), else the package's.
The rules (tolerances, sample and hold, interpolation) are in docs/conformance.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..conformance import check
from ..cosim.scenario import FLAVOURS
from ..paths import scenario_folder
from . import build_dir_option, command


def _command(args: argparse.Namespace) -> int:
    scenarios = args.scenarios or sorted(scenario_folder().glob("*.toml"))
    if args.result is not None and len(scenarios) != 1:
        raise ValueError(f"--result {args.result}: give exactly one scenario to check it against")
    if (args.map or args.instance or args.rows_after_step) and args.result is None:
        raise ValueError("--map, --instance and --rows-after-step describe a --result file; give --result FILE")
    rename = check.column_mapping(args.map or [])
    passed = []
    for scenario in scenarios:
        report = check.check_scenario(Path(scenario), args.result, rename, args.instance, args.rows_after_step,
                                      fmus=args.fmus, build_missing=True)
        print(report.text(details=args.verbose or not report.passed))
        passed.append(report.passed)
    if len(passed) > 1:
        print(f"{sum(passed)} of {len(passed)} scenarios pass")
    return 0 if all(passed) else 1


def register(subparsers) -> None:
    p = command(subparsers, "check", __doc__, _command)
    p.add_argument("scenarios", type=Path, nargs="*", metavar="SCENARIO",
                   help="scenario file(s) (.toml); default: every scenario in scenarios/ (of the current "
                        "directory if it has one, else the package's)")
    p.add_argument("--result", type=Path, metavar="FILE",
                   help="a CSV another tool wrote (time first, a header of names) instead of running the FMUs")
    p.add_argument("--map", action="append", metavar="COLUMN=SIGNAL",
                   help="read the result's column COLUMN as reference signal SIGNAL (repeatable)")
    p.add_argument("--fmus", choices=FLAVOURS, help="run the FMUs of this flavour (python, native, native-fmi2, "
                   "native-fmi3; default: the scenario's fmus, else python)")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="print every signal's verdict of a passing scenario too (a failing one's are always printed)")
    p.add_argument("--instance", metavar="NAME", help="prefix NAME. to the result's names that have no instance")
    p.add_argument("--rows-after-step", action="store_true",
                   help="the result's row labelled t holds the values after the step from t (fmpy's simulate_ssp): "
                        "relabel each to t + step and judge from StartTime + StepSize")
    build_dir_option(p)
