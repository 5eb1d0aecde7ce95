"""Running a scenario in libcosim, the Open Simulation Platform's C++ master (libcosimpy),
as a second, independent master: from the scenario file (the execution built through
libcosimpy's API) or from an exported .ssp (libcosim's own SSP reader).

libcosim's fixed-step master exchanges values Jacobi-style, after an initial exchange, so
its runs match the scenario's Jacobi reference with initial exchange (docs/conformance.md).
From the scenario, the schedule is applied through libcosim's override manipulator at its
communication points; from the .ssp, by the package's schedule component.

Run it in a subprocess (`run_in_subprocess`, or `python -m obbcpg.cosim.libcosim`): the
pythonfmu FMUs need numpy importable in libcosim's Python, and pythonfmu 0.7.0 can abort
the process at exit.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .recorder import write_csv
from .scenario import FLAVOURS, load_scenario
from .schedule import InputSchedule
from .system import Scenario

NANOSECONDS = 1_000_000_000


def _ns(seconds: float) -> int:
    return round(seconds * NANOSECONDS)


def _typed(execution, kind: str, what: str):
    """The libcosimpy method for one FMI type, e.g. _typed(ex, "Real", "connect_{}_variables")."""
    return getattr(execution, what.format(kind.lower()))


def build_execution(scenario: Scenario, ssp: Path | None = None):
    """(execution, slave index by instance name) for the scenario, from the scenario itself
    or, given `ssp`, from that package."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimSlave import CosimLocalSlave

    if ssp is not None:
        execution = CosimExecution.from_ssp_file(str(ssp), step_size=_ns(scenario.step))
        return execution, {name: execution.slave_index_from_instance_name(name) for name in scenario.instances}
    execution = CosimExecution.from_step_size(_ns(scenario.step))
    index = {name: execution.add_local_slave(CosimLocalSlave(fmu_path=str(inst.fmu), instance_name=name))
             for name, inst in scenario.instances.items()}
    for name, inst in scenario.instances.items():
        for v, value in inst.parameters:
            _typed(execution, v.type, "{}_initial_value")(index[name], v.value_reference, value)
    for c in scenario.connections:
        _typed(execution, c.source.type, "connect_{}_variables")(index[c.source.instance], c.source.value_reference,
                                                                 index[c.target.instance], c.target.value_reference)
    return execution, index


def run(scenario: Scenario, ssp: Path | None = None) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Run the scenario in libcosim; (names, times s, values[row, column]) of its recorded Real
    and Integer variables at the recorded points, the start included (libcosim's time-series
    observer records every step; it keeps no Booleans, and no reference signal is one)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution, index = build_execution(scenario, ssp)
    record = [v for v in scenario.record if v.type in ("Real", "Integer")]
    observer = CosimObserver.create_time_series(buffer_size=scenario.steps + 1)
    execution.add_observer(observer)
    for v in record:
        observer.start_time_series(index[v.instance], v.value_reference, getattr(CosimVariableType, v.type.upper()))
    override = CosimManipulator.create_override()
    execution.add_manipulator(override)
    schedule = InputSchedule(scenario)
    segments = [(None, scenario.stop)]  # (communication point whose inputs to set, run until s)
    if ssp is None and schedule:  # from the scenario: each change set where its step starts
        ends = [t for t, _, _ in schedule.rows[1:]] + [scenario.stop]
        segments = [(point, end) for (_, point, _), end in zip(schedule.rows, ends)]
    for point, end in segments:
        for path, value in (schedule.at(point).items() if point is not None else ()):
            v = scenario.variable(path)
            _typed(override, v.type, "slave_{}_values")(index[v.instance], [v.value_reference], [value])
        if not execution.simulate_until(_ns(end)):
            raise RuntimeError(f"{scenario.path}: libcosim failed before t = {end:g} s")
    columns = []
    for v in record:
        samples = _typed(observer, v.type, "time_series_{}_samples")
        times, steps, values = samples(index[v.instance], v.value_reference, 0, scenario.steps + 1)
        if len(steps) == scenario.steps:  # libcosimpy 0.0.6 drops the last sample when step 0 is among them
            more = samples(index[v.instance], v.value_reference, scenario.steps, 1)
            steps, values = list(steps) + list(more[1]), list(values) + list(more[2])
        if list(steps) != list(range(scenario.steps + 1)):
            raise RuntimeError(f"{scenario.path}: libcosim recorded steps {steps[0]}..{steps[-1]} of {v.path}, "
                               f"expected 0..{scenario.steps}")
        columns.append(values)
    rows = np.arange(0, scenario.steps + 1, scenario.record_every)
    at = np.array([scenario.time(int(n)) for n in rows])
    return [v.path for v in record], at, np.column_stack(columns)[rows]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m obbcpg.cosim.libcosim", description=__doc__.split("\n")[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("out", type=Path, help="the CSV to write (time, then instance.variable columns)")
    parser.add_argument("--ssp", type=Path, help="run this exported package instead of building from the scenario")
    parser.add_argument("--fmus", choices=FLAVOURS, help="the flavour of the scenario's FMUs (default: its fmus)")
    parser.add_argument("--seconds", action="store_true", help="print the wall time of the run (load, step, record)")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario, fmus=args.fmus, build_missing=True)
    except ValueError as error:
        print(f"libcosim: {error}", file=sys.stderr)
        return 2
    started = time.perf_counter()
    try:
        names, times, values = run(scenario, args.ssp)
    except (RuntimeError, AssertionError) as error:  # libcosimpy asserts on a package it cannot load
        print(f"libcosim: {scenario.path}: {error or 'libcosim could not run it'}", file=sys.stderr)
        return 1
    if args.seconds:
        print(f"libcosim run: {time.perf_counter() - started!r} s")
    write_csv(args.out, names, times, values, [scenario.variable(n).type != "Real" for n in names])
    return 0


def run_in_subprocess(scenario_file: Path, out: Path, ssp: Path | None = None, timeout: float = 600,
                      fmus: str | None = None) -> Path:
    """Run `python -m obbcpg.cosim.libcosim` in a fresh process (`fmus`: the flavour of the
    scenario's FMUs); the CSV it writes, or RuntimeError with its stderr."""
    command = [sys.executable, "-m", "obbcpg.cosim.libcosim", str(scenario_file), str(out)]
    if ssp is not None:
        command += ["--ssp", str(ssp)]
    if fmus is not None:
        command += ["--fmus", fmus]
    done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    if not out.is_file():
        raise RuntimeError(f"libcosim on {scenario_file}: exit {done.returncode}: {done.stderr.strip()[-2000:]}")
    return out


if __name__ == "__main__":
    sys.exit(main())
