"""Exit status of fmpy's `simulate_ssp` on an exported package, run after run.

    python bench/ssp_exit.py [--runs 100] [--fmus native] [--ssp PACKAGE] [SCENARIO]

exports SCENARIO (default: the package's hexapod_transitions; its FMUs from the build
folder in force, built there when missing) with the FMUs of `--fmus` (the schedule's
SignalTable in the same flavour), or takes `--ssp`, and
runs fmpy's `simulate_ssp` on it `--runs` times, each in a fresh process (an abort at exit
shows only in the exit status: rc 134, `corrupted double-linked list`). Prints the exit
statuses counted, the first lines of a failing run's stderr, and whether the first run's
result passes `obbcpg check` (--rows-after-step). Exit 1 when a run failed.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

from obbcpg.cosim.scenario import FLAVOURS, load_scenario
from obbcpg.cosim.ssp import export_ssp
from obbcpg.paths import SCENARIOS

#: One run: fmpy's simulate_ssp with the scenario's start values, the result as fmpy.util writes it.
RUN = """
import sys
from fmpy.util import write_csv
from obbcpg.cosim.scenario import load_scenario
from obbcpg.cosim.ssp import simulate_exported
scenario = load_scenario(sys.argv[1], fmus=sys.argv[2])
result = simulate_exported(scenario, sys.argv[3])
if len(sys.argv) > 4:
    write_csv(sys.argv[4], result[: scenario.steps])
"""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenario", nargs="?", type=Path, default=SCENARIOS / "hexapod_transitions.toml")
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--fmus", choices=FLAVOURS, default="native")
    parser.add_argument("--ssp", type=Path, help="run this package instead of exporting the scenario")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario, fmus=args.fmus)
    with tempfile.TemporaryDirectory(prefix="obbcpg_ssp_exit_") as tmp:
        ssp = args.ssp or export_ssp(scenario, Path(tmp) / f"{scenario.name}.ssp")
        first = Path(tmp) / "first.csv"
        codes, failure = Counter(), None
        for run in range(args.runs):
            command = [sys.executable, "-c", RUN, str(args.scenario), args.fmus, str(ssp)] + ([str(first)] if run == 0 else [])
            done = subprocess.run(command, capture_output=True, text=True)
            codes[done.returncode] += 1
            if done.returncode and failure is None:
                failure = done.stderr.strip().splitlines()[-3:]
        print(f"{scenario.name} ({args.fmus}, {ssp.name}): {args.runs} runs of simulate_ssp, exit statuses "
              + ", ".join(f"{code}: {n}" for code, n in sorted(codes.items())))
        if failure:
            print("first failure: " + " | ".join(failure))
        if first.is_file():
            check = subprocess.run([sys.executable, "-m", "obbcpg.cli", "check", str(args.scenario), "--fmus",
                                    args.fmus, "--result", str(first), "--rows-after-step"], capture_output=True, text=True)
            print("first run: " + (check.stdout.strip().splitlines() or [check.stderr.strip()])[-1])
    return 1 if set(codes) != {0} else 0


if __name__ == "__main__":
    sys.exit(main())
