"""What `obbcpg run` reports from a co-simulation result: the gait and speed per segment.

Segments are cut at the schedule's transition times. The gait metrics are those of
`analysis.gait` (docs/network.md), computed from the co-simulation trace sampled at
the CPG's update instants t = k * update_period: from the legs' foot contacts when the
scenario has legs (swing = not in contact), else from the CPG's flexor/extensor outputs.
A physical body's contacts (fmi.kinds `Kind.physical`: MujocoHexapod) are sampled half an update
later, at t = (k + 1/2) * update_period: a foot commanded down at an update touches the
ground some ms later, so at the update instant itself it is still in the air.
A lone OBB (ObbCpg) gets its period and the duty of each neuron instead (Section III.A).
Mean body speed per segment is distance over time from `body_position`. With the legs'
`stability_margin` (core.stability), each segment also gets its minimum margin and the
time spent unstable (margin < 0), each recorded value held until the next row. With the CPG's
flexor/extensor outputs recorded, each segment counts its silent (leg, update) pairs, both
outputs of the leg silent at the update, whatever the gait is read from.
These reports are the one definition of every segment measure: `obbcpg run` prints them,
the pictures draw them and a sweep's row holds them (analysis.measures).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..core.timing import TIME_TOLERANCE
from ..cosim.recorder import Result
from ..fmi.catalog import declaration_of, network_of
from .gait import GaitMetrics, duty_text, gait_metrics, groups_text, silent_updates, steady_period


@dataclass(frozen=True)
class Signals:
    """Where the interesting columns of a result are."""

    cpg: str | None  #: the first instance with an update period (cosim.system.Instance.update_period)
    update_period: float | None  #: s
    legs: tuple[str, ...]  #: leg names, in column order
    reference_leg: str | None  #: the network's reference leg for phases (None: the first leg)
    contact: tuple[str, ...]  #: contact columns (one per leg), or ()
    flexor: tuple[str, ...]  #: CPG flexor columns per leg (recorded for every leg), or ()
    extensor: tuple[str, ...]
    neurons: tuple[str, ...]  #: a lone OBB's v_i, v_j columns, or ()
    velocity: str | None
    position: str | None
    margin: str | None  #: the legs' stability_margin column, or None
    reversibilities: tuple[str, ...]  #: r_*_eff columns
    contact_offset: float = 0.0  #: contacts sampled at (k + contact_offset) * update_period


def find_signals(result: Result) -> Signals:
    """Find the CPG, legs, body and reversibility columns of a result by their variable names."""
    s = result.scenario
    names = set(result.names)
    clocked = next((inst for inst in s.instances.values() if inst.update_period is not None), None)
    cpg, period = (None, None) if clocked is None else (clocked.name, clocked.update_period)

    def per_leg(prefix: str) -> dict[str, str]:
        found = {}
        for name in result.names:
            m = re.fullmatch(rf"[^.]+\.{prefix}_(\w+)", name)
            if m:
                found.setdefault(m.group(1), name)
        return found

    contact, flexor, extensor = per_leg("contact"), per_leg("flexor"), per_leg("extensor")
    if contact:
        legs = tuple(contact)
    else:
        legs = tuple(leg for leg in flexor if leg in extensor)
    commanded = all(leg in flexor and leg in extensor for leg in legs)
    neurons = tuple(n for n in (f"{cpg}.v_i", f"{cpg}.v_j") if n in names) if cpg else ()
    velocity = next((n for n in result.names if n.endswith(".body_velocity")), None)
    position = next((n for n in result.names if n.endswith(".body_position")), None)
    margin = next((n for n in result.names if n.endswith(".stability_margin")), None)
    reversibilities = tuple(n for n in result.names if re.fullmatch(r"[^.]+\.r_\w+_eff", n))
    physical = any((d := declaration_of(s.instances[c.split(".")[0]].model_name)) is not None
                   and d.kind_entry.physical for c in contact.values())
    return Signals(cpg, period, legs, _reference_leg(s, cpg), tuple(contact[leg] for leg in legs if contact),
                   tuple(flexor[leg] for leg in legs if commanded), tuple(extensor[leg] for leg in legs if commanded),
                   neurons if len(neurons) == 2 else (), velocity, position, margin, reversibilities,
                   0.5 if physical else 0.0)


def _reference_leg(scenario, cpg: str | None) -> str | None:
    """The reference leg of the CPG instance's network (None for an FMU that is not ours)."""
    if cpg is None:
        return None
    network = network_of(scenario.instances[cpg].model_name)
    return None if network is None else network.reference_leg


def update_rows(result: Result, period: float, offset: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(update indices k, row index per k): the last recorded row at or before t = (k + offset) * period."""
    t = result.times()
    first = int(np.ceil(t[0] / period - offset - TIME_TOLERANCE))
    last = int(np.floor(t[-1] / period - offset + TIME_TOLERANCE))
    k = np.arange(first, last + 1)
    at = (k + offset) * period
    rows = np.searchsorted(t, at * (1 + TIME_TOLERANCE) + TIME_TOLERANCE * period, side="right") - 1
    return k, rows


def transition_update(time: float, period: float) -> int:
    """The first CPG update under an input set at communication point `time` (s): inputs are
    in force for the updates after the point (core.timing)."""
    return int(np.floor(time / period + TIME_TOLERANCE)) + 1


@dataclass(frozen=True)
class SegmentReport:
    label: str
    t0: float  #: s
    t1: float  #: s
    first_update: int
    updates: int
    reversibilities: dict[str, int]  #: r_*_eff at the end of the segment
    gait: GaitMetrics | None  #: legged scenarios
    obb: tuple[int, Fraction, Fraction] | None  #: lone OBB: (period, duty i, duty j), None if not periodic
    source: str  #: what the metrics were computed from
    mean_speed: float | None  #: m/s over the segment
    steady_speed: float | None  #: m/s from the gait's convergence to the segment's end
    min_margin: float | None = None  #: m, least stability margin in the segment
    unstable_time: float | None = None  #: s with stability margin < 0 in the segment
    silent: int | None = None  #: (leg, update) pairs with the CPG's flexor and extensor both silent; None: not recorded


def segment_reports(result: Result) -> list[SegmentReport]:
    """One report per segment of the run (cut at the schedule's times), from the rows recorded."""
    sig = find_signals(result)
    s = result.scenario
    t = result.times()
    if len(t) < 2:
        return []
    cuts = [c.time for c in s.schedule if c.time < t[-1]]
    labels = ["start"] + [c.label or f"t = {c.time:g} s" for c in s.schedule][: len(cuts)]
    bounds = [t[0], *cuts, t[-1]]
    reports = []
    measured = resolves_updates(result, sig)
    if measured:
        k, rows = update_rows(result, sig.update_period, sig.contact_offset if sig.contact else 0.0)
        at_update = update_rows(result, sig.update_period)
    for i, label in enumerate(labels):
        t0, t1 = bounds[i], bounds[i + 1]
        gait = obb = None
        source = ""
        first, count, silent = 0, 0, None
        if measured:
            k0 = transition_update(t0, sig.update_period) if i else int(k[0])
            k1 = transition_update(t1, sig.update_period) if i < len(labels) - 1 else int(k[-1]) + 1
            sel = rows[(k >= k0) & (k < k1)]
            first, count = k0, len(sel)
            if sig.flexor:  # the commands at the updates themselves, whatever the gait is read from
                commanded = at_update[1][(at_update[0] >= k0) & (at_update[0] < k1)]
                silent = int(silent_updates(bits(result, sig.flexor, commanded),
                                            bits(result, sig.extensor, commanded)).sum())
            if sig.contact:
                stance = bits(result, sig.contact, sel)
                gait = _metrics(~stance, stance, sig.legs, sig.reference_leg)
                source = "leg contacts"
            elif sig.flexor:
                gait = _metrics(bits(result, sig.flexor, sel), bits(result, sig.extensor, sel), sig.legs,
                                sig.reference_leg)
                source = "CPG outputs"
            elif sig.neurons:
                v = bits(result, sig.neurons, sel)
                found = steady_period(v)
                if found is not None:
                    start, period = found
                    cycle = v[start: start + period]
                    obb = (period, Fraction(int(cycle[:, 0].sum()), period), Fraction(int(cycle[:, 1].sum()), period))
                source = "neuron outputs"
        r_end = {}
        end_row = int(np.searchsorted(t, t1 - TIME_TOLERANCE * max(1.0, abs(t1)), side="left")) - 1
        end_row = max(end_row, 0)
        for name in sig.reversibilities:
            r_end[name.split(".", 1)[1]] = int(result.column(name)[end_row])
        mean = steady = None
        if sig.position is not None:
            pos = result.column(sig.position)
            mean = _speed(t, pos, t0, t1)
            if gait is not None and gait.settled and sig.update_period is not None:
                steady = _speed(t, pos, max(t0, (first + gait.convergence) * sig.update_period), t1)
        margin = (None, None) if sig.margin is None else margin_summary(t, result.column(sig.margin), t0, t1)
        reports.append(SegmentReport(label, t0, t1, first, count, r_end, gait, obb, source, mean, steady, *margin,
                                     silent))
    return reports


def bits(result: Result, names: tuple[str, ...], rows=slice(None)) -> np.ndarray:
    """The 0/1 columns `names` at `rows` (default all), as a bool array (rows x names)."""
    return np.column_stack([result.column(c)[rows] for c in names]).astype(bool)


def resolves_updates(result: Result, sig: Signals) -> bool:
    """Whether the record samples every CPG update (gait metrics need one row per update;
    a record coarser than the updates would be sampled into long runs of repeated rows),
    and mid-update for a physical body's contacts."""
    t = result.times()
    if sig.update_period is None or len(t) < 2:
        return False
    interval = t[1] - t[0]
    if sig.contact and sig.contact_offset:  # a row at every mid-update instant
        half = sig.update_period * sig.contact_offset
        return half >= interval * (1 - TIME_TOLERANCE) and abs(half / interval - round(half / interval)) < 1e-6
    return sig.update_period >= interval * (1 - TIME_TOLERANCE)


def margin_summary(t: np.ndarray, margin: np.ndarray, t0: float, t1: float) -> tuple[float, float]:
    """(least margin in m, time in s with margin < 0) over rows t0 <= t < t1, each value held to the next row."""
    rows = np.flatnonzero((t >= t0 - 1e-9) & (t < t1 - 1e-9))
    if len(rows) == 0:
        return float("nan"), 0.0
    ends = np.minimum(t[np.minimum(rows + 1, len(t) - 1)], t1)
    held = np.where(rows + 1 < len(t), ends - t[rows], 0.0)
    return float(margin[rows].min()), float(held[margin[rows] < 0].sum())


def _metrics(swing, stance, legs, reference: str | None) -> GaitMetrics | None:
    if len(swing) < 2:
        return None
    return gait_metrics(swing, stance, legs, reference=reference if reference in legs else None)


def _speed(t: np.ndarray, pos: np.ndarray, t0: float, t1: float) -> float | None:
    i0 = int(np.searchsorted(t, t0 - 1e-9, side="left"))
    i1 = int(np.searchsorted(t, t1 + 1e-9, side="right")) - 1
    if i1 <= i0:
        return None
    return float((pos[i1] - pos[i0]) / (t[i1] - t[i0]))


def format_summary(result: Result, reports: list[SegmentReport]) -> str:
    """The summary table: one row per segment, columns aligned."""
    sig = find_signals(result)
    legged = any(r.gait is not None for r in reports)
    header = ["segment", "time (s)", "r in force", "period", "duty"]
    if legged:
        header += ["least in stance", "swing groups (onset order)"]
    if sig.position is not None:
        header += ["mean speed (m/s)", "steady (m/s)"]
    if sig.margin is not None:
        header += ["min margin (mm)", "unstable (s)"]
    rows = [header]
    for r in reports:
        row = [r.label, f"{r.t0:g}-{r.t1:g}", ", ".join(f"{k}={v}" for k, v in r.reversibilities.items()) or "-"]
        if r.gait is not None and r.gait.settled:
            g = r.gait
            row += [f"{g.period} upd = {g.period * sig.update_period:g} s", duty_text(g), str(g.min_stance),
                    groups_text(g.swing_groups)]
        elif r.obb is not None:
            row += [f"{r.obb[0]} upd = {r.obb[0] * sig.update_period:g} s", f"i {r.obb[1]}, j {r.obb[2]}"]
        else:
            row += ["not periodic" if r.source else "not measured", "-"] + (["-", "-"] if legged else [])
        if sig.position is not None:
            row += ["-" if r.mean_speed is None else f"{r.mean_speed:.4f}",
                    "-" if r.steady_speed is None else f"{r.steady_speed:.4f}"]
        if sig.margin is not None:
            row += [f"{r.min_margin * 1000:.2f}", f"{r.unstable_time:g}"]
        rows.append(row)
    widths = [max(len(row[i]) for row in rows if i < len(row)) for i in range(len(header))]
    lines = []
    if sig.update_period is not None and not resolves_updates(result, sig):
        lines.append(f"gait not measured: the CPG updates every {sig.update_period:g} s, more often than the "
                     f"record samples (every {result.times()[1] - result.times()[0]:g} s)")
    if reports and reports[0].source:
        when = "half-way through each CPG update" if sig.contact and sig.contact_offset else "at the CPG updates"
        lines.append(f"gait from the {reports[0].source}, sampled {when} (every {sig.update_period:g} s); "
                     f"steady = from the segment's convergence on")
    for row in rows:
        lines.append("  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip())
    return "\n".join(lines)
