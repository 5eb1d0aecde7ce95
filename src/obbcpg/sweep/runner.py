"""One run of a sweep, and the row it gives (the same on a Dask worker and in a plain loop).

A row holds the run number, the swept values, then per segment of the base (cut at its
schedule's times; a network base has one), all from the CPG's flexor/extensor outputs at
its updates (latched as in analysis.gait): the gait's name (the preset whose swing-group
cycle it repeats, else "N-beat"), period (updates), duty factors, swing groups,
convergence (updates from the segment's start until the outputs repeat), silent updates
(leg x update with flexor and extensor both silent), deadlock (a leg that no longer
alternates in the steady cycle); the mean body speed (m/s, from the legs' body
position) and the least stability margin (m), co-simulations with legs; for a physical body
(MujocoHexapod, analysis.physics) also the cost of transport and when it fell (s, blank:
it did not). Then the run's wall time (s), of which a co-simulation's set-up (its instances
taken, set up and initialised) and stepping (the master's run), status and error. Runs given
an InstancePool reuse its FMUs and instances (cosim.pool).
A run that fails is a row with status `failed` and the error, never the end of the sweep.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.gait import GaitMetrics, gait_metrics
from ..analysis.physics import physics_reports
from ..analysis.segments import segment_reports, update_rows
from ..core.fast import FastCpg
from ..core.network import NetworkModel
from ..cosim.master import CoSimulationError, Master
from ..cosim.pool import InstancePool
from ..cosim.recorder import Result
from ..fmi.catalog import network_of
from .spec import Sweep, run_scenario_for

#: Per-segment measures, in column order.
SEGMENT_FIELDS = ("gait", "period", "duty", "swing_groups", "convergence", "silent", "deadlock", "mean_speed",
                  "min_margin", "cost_of_transport", "fell_at")
#: A segment has settled when its outputs repeat over at least this share of its updates
#: (analysis.gait.steady_period: a shorter tail can pass for a short period).
COVER = 0.5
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


def gait_names(network: NetworkModel) -> dict[tuple, str]:
    """Swing-group cycle (rotation-free) -> preset name, for naming the gaits a run settles into."""
    names = {}
    for name in network.preset_names:
        preset = network.preset(name)
        r = network.reversibilities(preset.r_by_group)
        m = _network_metrics(network, r, preset.potentials, 2 * preset.orbit.transient + 4 * preset.orbit.period)
        names.setdefault(_cycle(m.swing_groups), name)
    return names


def _cycle(groups) -> tuple:
    """Swing groups as a cycle that starts at its least rotation, each group sorted."""
    groups = [tuple(sorted(g)) for g in groups]
    return min(tuple(groups[i:] + groups[:i]) for i in range(len(groups))) if groups else ()


def _deadlocked(m: GaitMetrics) -> bool:
    return m.settled and any(d in (0, 1) for d in m.duty.values())


def _name(m: GaitMetrics | None, names: dict[tuple, str]) -> str:
    if m is None or not m.settled:
        return "not periodic"
    if _deadlocked(m):
        return "deadlock"
    return names.get(_cycle(m.swing_groups), f"{len(m.swing_groups)}-beat")


def _duty(m: GaitMetrics) -> str:
    duties = sorted(set(m.duty.values()))
    return str(duties[0]) if len(duties) == 1 else f"{duties[0]}..{duties[-1]}"


def _cells(m: GaitMetrics | None, names: dict[tuple, str], silent: int, report=None, physics=None) -> list[Any]:
    """A segment's cells; `report` its SegmentReport (runs with legs), `physics` its PhysicsReport."""
    settled = m is not None and m.settled
    blank = lambda value: "" if value is None else value  # noqa: E731
    return [_name(m, names), m.period if settled else "", _duty(m) if settled else "",
            " ".join("{" + ",".join(g) + "}" for g in m.swing_groups) if settled else "",
            m.convergence if settled else "", silent, "yes" if m is not None and _deadlocked(m) else "no",
            blank(report and report.mean_speed), blank(report and report.min_margin),
            blank(physics and physics.cost_of_transport), blank(physics and physics.fell_at)]


def _network_metrics(network: NetworkModel, r, potentials, updates: int) -> GaitMetrics:
    cpg = FastCpg(network.topology, r, potentials)
    v = np.empty((updates + 1, len(network.topology.neurons)), dtype=bool)
    v[0] = cpg.v
    for k in range(1, updates + 1):
        v[k] = cpg.step()
    swing, stance = network.leg_arrays(v)
    return gait_metrics(swing, stance, network.legs, reference=network.reference_leg, cover=COVER)


def _run_network(sweep: Sweep, values: dict[str, Any], names) -> list[Any]:
    net = sweep.network
    given = sweep.base | values
    r = net.reversibilities({g: given[f"r_{g}"] for g in net.groups})
    potentials = given.get("potentials") or net.preset(given["gait"]).potentials
    m = _network_metrics(net, r, potentials, sweep.updates)
    return _cells(m, names, sum(m.silent.values()))


def _cpg_metrics(result: Result, period: float | None, k0: int, k1: int) -> GaitMetrics | None:
    """Gait metrics of updates [k0, k1) from the CPG's flexor/extensor outputs (None if not recorded)."""
    pairs = [(f, f.replace(".flexor_", ".extensor_")) for f in result.names if ".flexor_" in f]
    pairs = [(f, e) for f, e in pairs if e in result.names]
    if period is None or not pairs:
        return None
    k, rows = update_rows(result, period)
    sel = rows[(k >= k0) & (k < k1)]
    if len(sel) < 2:
        return None
    swing = np.column_stack([result.column(f)[sel] for f, _ in pairs])
    stance = np.column_stack([result.column(e)[sel] for _, e in pairs])
    return gait_metrics(swing, stance, [f.split(".flexor_")[1] for f, _ in pairs], cover=COVER)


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
    period = next((float(inst.start_value(inst.variables["update_period"])) for inst in scenario.instances.values()
                   if "update_period" in inst.variables), None)
    cells = []
    reports = segment_reports(result)
    physics = {p.label: p for p in physics_reports(result, reports)}
    for report in reports:
        m = _cpg_metrics(result, period, report.first_update, report.first_update + report.updates) or report.gait
        cells += _cells(m, names, 0 if m is None else sum(m.silent.values()), report, physics.get(report.label))
    return cells


def run_one(sweep: Sweep, number: int, values: dict[str, Any], names: dict[tuple, str],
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
    except (CoSimulationError, ValueError, ArithmeticError) as failure:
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

