"""`obbcpg run SCENARIO`: co-simulate a scenario with fmpy (docs/scenarios.md).

Writes results/<scenario>/<scenario>.csv (time first, `instance.variable` columns,
Booleans 0/1) and, unless --no-plots, <scenario>.png (gait diagram, body speed,
reversibilities in force; for a physical body also <scenario>_physics.png),
and prints the gait, mean body speed and stability margin per segment between transitions
(for a physical body also the physics table of analysis.physics);
with --animate also <scenario>.gif (`obbcpg animate`). When an FMU fails mid-run, the rows
up to the failure are written and the exit code is 1; a failed or interrupted run never
replaces an earlier result: when <scenario>.csv exists, its rows go to
<scenario>_failed.csv (and its pictures to <scenario>_failed*.png) instead, and the
message says so. Every file is written whole or not at all (temporary name, then rename).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..analysis.physics import format_physics, physics_reports
from ..analysis.segments import format_summary, segment_reports
from ..conformance.crosscheck import read_table
from ..cosim.master import CoSimulationError, Master
from ..cosim.recorder import Result
from ..cosim.coupling import ALGORITHMS
from ..cosim.scenario import FLAVOURS, load_scenario
from . import ProgressBar, build_dir_option, command, file_argument, output_folder, require


def _stem(out: Path, name: str, failed: bool) -> tuple[str, str]:
    """The file name stem of a run's outputs, and what the message adds about a result kept."""
    if failed and (out / f"{name}.csv").exists():
        return f"{name}_failed", f"; the earlier result {out / f'{name}.csv'} is kept"
    return name, ""


def _run(master: Master, out: Path, bar: ProgressBar | None) -> tuple[Result, CoSimulationError | None]:
    """(the result, the failure or None) of the run of an entered master. On Ctrl-C the rows so
    far are written (when there are any) and a KeyboardInterrupt saying where goes on."""
    try:
        return master.run(), None
    except CoSimulationError as error:
        return error.result, error
    except KeyboardInterrupt:
        result, name = master.result, master.scenario.name
        if result is not None and result.rows:
            result.error = "interrupted"
            stem, kept = _stem(out, name, True)
            path = result.write_csv(out / f"{stem}.csv")
            raise KeyboardInterrupt(f"interrupted; rows up to t = {result.times()[-1]:g} s in {path}{kept}") from None
        raise
    finally:
        if bar:
            bar.end()


def _command(args: argparse.Namespace) -> int:
    if not args.no_plots or args.animate:
        require("plot", "pictures", "" if args.animate else "; or give --no-plots")
    scenario = load_scenario(args.scenario, fmus=args.fmus, build_missing=True)
    out = output_folder(args.out, "--out") or Path("results") / scenario.name
    bar = ProgressBar(scenario.name, scenario.stop, scenario.start) if sys.stderr.isatty() else None
    try:
        with Master(scenario, algorithm=args.algorithm, progress=bar) as master:
            result, failure = _run(master, out, bar)
    except CoSimulationError as error:  # refused while loading or initialising (a native FMU): nothing to record
        print(f"obbcpg run: {scenario.path}: {error}", file=sys.stderr)
        return 1
    stem, kept = _stem(out, scenario.name, failure is not None)
    csv = result.write_csv(out / f"{stem}.csv")
    algorithm = args.algorithm or scenario.algorithm
    print(f"{scenario.name}: {scenario.description}")
    print(f"{len(scenario.instances)} FMU instance(s), {algorithm}, step {scenario.step:g} s, "
          f"{scenario.start:g}..{scenario.stop:g} s")
    if result.rows >= 2:
        reports = segment_reports(result)
        print(format_summary(result, reports))
        physics = physics_reports(result, reports)
        if physics:
            print(format_physics(physics))
        if not args.no_plots:
            from ..plot.run import plot_result, plot_transitions

            print(f"picture: {plot_result(result, out / f'{stem}.png', reports)}")
            close_up = plot_transitions(result, out / f"{stem}_transitions.png")
            if close_up is not None:
                print(f"picture: {close_up}")
            if physics:
                from ..plot.physics import plot_physics

                print(f"picture: {plot_physics(result, out / f'{stem}_physics.png', reports)}")
    print(f"results: {csv} ({result.rows} rows)")
    if args.animate and result.rows >= 2:
        from ..plot.animate import animate

        table = read_table(csv)
        bar = ProgressBar(f"{stem}.gif", table.time[-1], table.time[0]) if sys.stderr.isatty() else None
        try:
            movies = animate(load_scenario(scenario.path), table.time, table.columns(), out / f"{stem}.gif",
                             name=str(csv), progress=bar)
        finally:
            if bar:
                bar.end()
        for path in movies:
            print(f"animation: {path}")
    if failure is not None:
        print(f"obbcpg run: {scenario.path}: {failure}; results up to t = {result.times()[-1]:g} s written to "
              f"{csv}{kept}", file=sys.stderr)
        return 1
    return 0


def register(subparsers) -> None:
    p = command(subparsers, "run", __doc__, _command)
    file_argument(p, "scenario", "scenario file (.toml), e.g. scenarios/hexapod_transitions.toml")
    p.add_argument("--fmus", choices=FLAVOURS, help="which flavour of the FMUs: python (pythonfmu, build/), native "
                   "(C, FMI 2, build/native/fmi2/), native-fmi2, native-fmi3 (default: the scenario's fmus, else python)")
    p.add_argument("--algorithm", choices=ALGORITHMS, help="master algorithm (default: the scenario's)")
    p.add_argument("--out", type=Path, help="results folder (default results/<scenario>)")
    p.add_argument("--no-plots", action="store_true", help="write the CSV and print the summary, no pictures")
    p.add_argument("--animate", action="store_true",
                   help="also write <scenario>.gif, the animation of `obbcpg animate` (a hexapod with legs)")
    build_dir_option(p)
