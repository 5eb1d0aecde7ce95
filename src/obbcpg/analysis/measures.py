"""A segment's measures as the cells of a sweep row (docs/sweeps.md, "The results file").

A co-simulation's cells are read off its segment reports -- `segments.SegmentReport`, what
`obbcpg run` prints, and for a physical body `physics.PhysicsReport` -- so a sweep row and
the run's report of the same segment never disagree. A network base (no co-simulation) is
measured by `network_gait`. The gait is named after the preset of the CPG's network whose
swing-group cycle and duty factor it repeats (`gait_names`); "<preset> groups" when it repeats
a preset's swing-group cycle at another duty factor (the tripod's two groups of three at 6/7 are
no tripod, whose feet are down half the time); else "N-beat"; "deadlock" when a leg no longer
alternates in the steady cycle (duty 0 or 1); "not periodic" when it has not settled.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.fast import FastCpg
from ..core.network import NetworkModel
from .gait import GaitMetrics, duty_text, gait_metrics, groups_text
from .physics import PhysicsReport
from .segments import SegmentReport

#: Per-segment measures, in column order.
MEASURES = ("gait", "period", "duty", "swing_groups", "convergence", "silent", "deadlock", "mean_speed",
            "min_margin", "cost_of_transport", "fell_at")


def network_gait(network: NetworkModel, r, potentials, updates: int) -> GaitMetrics:
    """The gait of `updates` updates of the network core (FastCpg) from `potentials` under `r`."""
    cpg = FastCpg(network.topology, r, potentials)
    v = np.empty((updates + 1, len(network.topology.neurons)), dtype=bool)
    v[0] = cpg.v
    for k in range(1, updates + 1):
        v[k] = cpg.step()
    swing, stance = network.leg_arrays(v)
    return gait_metrics(swing, stance, network.legs, reference=network.reference_leg)


def gait_names(network: NetworkModel) -> dict[tuple, tuple[str, str]]:
    """Swing-group cycle (rotation-free) -> (preset name, its duty text), for naming the gaits a run settles into."""
    names = {}
    for name in network.preset_names:
        preset = network.preset(name)
        r = network.reversibilities(preset.r_by_group)
        m = network_gait(network, r, preset.potentials, 2 * preset.orbit.transient + 4 * preset.orbit.period)
        names.setdefault(_cycle(m.swing_groups), (name, duty_text(m)))
    return names


def _cycle(groups) -> tuple:
    """Swing groups as a cycle that starts at its least rotation, each group sorted."""
    groups = [tuple(sorted(g)) for g in groups]
    return min(tuple(groups[i:] + groups[:i]) for i in range(len(groups))) if groups else ()


def deadlocked(m: GaitMetrics) -> bool:
    """Whether a leg no longer alternates in the steady cycle (duty 0 or 1)."""
    return m.settled and any(d in (0, 1) for d in m.duty.values())


def gait_name(m: GaitMetrics | None, names: dict[tuple, tuple[str, str]]) -> str:
    """The gait's name (module docstring)."""
    if m is None or not m.settled:
        return "not periodic"
    if deadlocked(m):
        return "deadlock"
    name, duty = names.get(_cycle(m.swing_groups), (None, None))
    if name is None:
        return f"{len(m.swing_groups)}-beat"
    return name if duty == duty_text(m) else f"{name} groups"


def cells(m: GaitMetrics | None, names: dict[tuple, tuple[str, str]], silent: int | None,
          report: SegmentReport | None = None, physics: PhysicsReport | None = None) -> list[Any]:
    """The MEASURES of one segment: its gait `m`, its silent (leg, update) pairs, and what its
    SegmentReport (runs with legs) and PhysicsReport (a physical body) say; blank: not measured."""
    settled = m is not None and m.settled
    blank = lambda value: "" if value is None else value  # noqa: E731
    return [gait_name(m, names), m.period if settled else "", duty_text(m) if settled else "",
            groups_text(m.swing_groups) if settled else "", m.convergence if settled else "", blank(silent),
            "yes" if m is not None and deadlocked(m) else "no",
            blank(report and report.mean_speed), blank(report and report.min_margin),
            blank(physics and physics.cost_of_transport), blank(physics and physics.fell_at)]


def segment_cells(report: SegmentReport, physics: PhysicsReport | None, names: dict[tuple, tuple[str, str]]) -> list[Any]:
    """The MEASURES of a co-simulation's segment, all from its reports."""
    return cells(report.gait, names, report.silent, report, physics)
