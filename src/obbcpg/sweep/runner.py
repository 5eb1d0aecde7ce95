"""One run of a sweep, and the row it gives (the same on a Dask worker and in a plain loop).

A row holds the run number, the swept values, then per segment of the base (cut at its
schedule's times; a network base has one) the measures of analysis.measures: a
co-simulation's read off the segment reports `obbcpg run` prints (analysis.segments, and
analysis.physics for a physical body), so a row and the run's report agree; a network
base's from the network core's flexor/extensor outputs at its updates. Then the run's wall
time (s), of which a co-simulation's set-up (its instances taken, set up and initialised)
and stepping (the master's run), status and error. Runs given an InstancePool reuse its
FMUs and instances (cosim.pool).
A run that fails is a row with status `failed` and the error, never the end of the sweep.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from ..analysis.measures import MEASURES, cells, gait_names, network_gait, segment_cells
from ..analysis.physics import physics_reports
from ..analysis.segments import segment_reports
from ..cosim.adapter import DamagedFmu
from ..cosim.master import CoSimulationError, Master
from ..cosim.pool import InstancePool
from ..cosim.recorder import Result
from ..fmi.catalog import network_of
from .spec import Sweep, run_scenario_for

#: Per-segment measures, in column order (analysis.measures).
SEGMENT_FIELDS = MEASURES
#: Measures of the whole run, after the segments.
RUN_FIELDS = ("wall_time_s", "setup_s", "stepping_s", "status", "error")
#: The columns of RUN_FIELDS that are times (they differ from run to run of the same values).
TIME_FIELDS = ("wall_time_s", "setup_s", "stepping_s")


def segment_labels(sweep: Sweep) -> list[str]:
    """The segments every run of the sweep has: s0 from the start, s1 from the first scheduled change, ..."""
    changes = len(sweep.scenario.schedule) if sweep.scenario is not None else 0
    return [f"s{i}" for i in range(changes + 1)]


def header(sweep: Sweep) -> list[str]:
    """The CSV header of the sweep's results."""
    return (["run"] + sweep.parameter_columns()
            + [f"{s}.{f}" for s in segment_labels(sweep) for f in SEGMENT_FIELDS] + list(RUN_FIELDS))


def _run_network(sweep: Sweep, values: dict[str, Any], names) -> list[Any]:
    net = sweep.network
    given = sweep.base | values
    r = net.reversibilities({g: given[f"r_{g}"] for g in net.groups})
    potentials = given.get("potentials") or net.preset(given["gait"]).potentials
    m = network_gait(net, r, potentials, sweep.updates)
    return cells(m, names, sum(m.silent.values()))


def _run_scenario(sweep: Sweep, values: dict[str, Any], names, fmus: dict[str, Path] | None,
                  pool: InstancePool | None, times: list[float]) -> list[Any]:
    """The run's segment cells; appends its set-up and stepping times (s) to `times`."""
    scenario = run_scenario_for(sweep.scenario, values, fmus)
    t0 = time.perf_counter()
    with Master(scenario, log=None, pool=pool) as master:
        t1 = time.perf_counter()
        times.append(t1 - t0)
        result = master.run()
        times.append(time.perf_counter() - t1)
    return result_cells(result, names)


def result_cells(result: Result, names: dict[tuple, tuple[str, str]]) -> list[Any]:
    """A co-simulation's segment cells, from the segment reports `obbcpg run` prints."""
    reports = segment_reports(result)
    physics = {p.label: p for p in physics_reports(result, reports)}
    return [cell for report in reports for cell in segment_cells(report, physics.get(report.label), names)]


def run_one(sweep: Sweep, number: int, values: dict[str, Any], names: dict[tuple, tuple[str, str]],
            fmus: dict[str, Path] | None = None, pool: InstancePool | None = None) -> list[Any]:
    """The row of run `number` (values from `Sweep.runs`); `fmus` are local copies of the base's FMUs,
    `pool` the instances to reuse (none: this run extracts, loads and frees its own)."""
    t0 = time.perf_counter()
    blank = [""] * (len(SEGMENT_FIELDS) * len(segment_labels(sweep)))
    times: list[float] = []
    try:
        cells = (_run_network(sweep, values, names) if sweep.network is not None
                 else _run_scenario(sweep, values, names, fmus, pool, times))
        status, error = "ok", ""
    except (CoSimulationError, ValueError, ArithmeticError, DamagedFmu) as failure:
        cells, status, error = blank, "failed", " ".join(str(failure).split())
    times += [""] * (len(TIME_FIELDS) - 1 - len(times))  # set-up and stepping, blank when not reached
    return [number] + sweep.cells(values) + cells + [time.perf_counter() - t0, *times, status, error]


def run_batch(sweep: Sweep, batch: list[tuple[int, dict[str, Any]]], names: dict[tuple, str],
              fmus: dict[str, Path] | None = None, pool: InstancePool | None = None) -> list[list[Any]]:
    """The rows of a batch of runs, in the batch's order."""
    return [run_one(sweep, number, values, names, fmus, pool) for number, values in batch]


def names_for(sweep: Sweep) -> dict[tuple, str]:
    """`gait_names` of the network whose presets name the sweep's gaits: the base's, or its CPG FMU's."""
    networks = [sweep.network] if sweep.network is not None else \
        [network_of(inst.model_name) for inst in sweep.scenario.instances.values()]
    network = next((n for n in networks if n is not None), None)
    return {} if network is None else gait_names(network)

