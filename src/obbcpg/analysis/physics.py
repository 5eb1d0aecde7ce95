"""What a physical body's run tells beyond the gait table (MujocoHexapod.fmu, docs/physics.md).

Per segment of `segments.segment_reports`, from the recorded rows of a plant whose contacts
are decided by the ground (fmi.kinds `Kind.physical`):

- duty: the CPG's (the extensor's share of the updates) and the body's (the share of
  recorded rows with the foot in contact), mean over the legs;
- period and swing groups, of the commands and of the contacts alike (`cycle`): the
  period is the smallest lag (in updates) at which the per-update pattern (contacts read
  half-way through each update) repeats best; the groups are, for each update of one
  period, the legs in the air in most of the segment's cycles -- robust to a contact that
  chatters now and then, where `analysis.gait` needs an exact repetition;
- agreement: the share of (update, leg) where the foot's contact half-way through the
  update equals the CPG's command (stance = extensor firing);
- speed: the segment's mean speed along the heading (body_position over time);
- slip: the mean horizontal speed of a foot between two rows in which it is in contact;
- turn: the change of heading (yaw, unwrapped) over the segment;
- max |roll|, max |pitch|; fall: the first time the body touches the floor (body_contact)
  or tilts past FALL_TILT;
- least stability margin (from the contact points) and time with margin < 0;
- cost of transport: muscle energy over (mass * g * distance walked).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..cosim.recorder import Result
from ..fmi.catalog import declaration_of
from ..paths import DATA
from .gait import groups_text
from .segments import SegmentReport, find_signals, margin_summary, update_rows

#: A tilt (roll or pitch, rad) past which the body counts as fallen: 30 degrees.
FALL_TILT = math.radians(30)
G = 9.81  #: m/s^2, as the MJCF's gravity


def cycle(air: np.ndarray, legs: tuple[str, ...], reference: str | None = None,
          longest: int = 12) -> tuple[int, list[tuple[str, ...]]] | None:
    """(period, legs in the air at each update of one period) of a (updates, legs) bool pattern,
    the period being the smallest lag within 1 % of the best self-agreement; None if too short.
    The updates start at the first with the `reference` leg in the air after one without it (the
    onset order of analysis.gait), else at the first with a leg in the air after one with none."""
    if len(air) < 4:
        return None
    lags = range(1, min(longest, len(air) // 2) + 1)
    agreement = [float((air[lag:] == air[:-lag]).mean()) for lag in lags]
    period = next(lag for lag, a in zip(lags, agreement) if a >= max(agreement) - 0.01)
    cycles = len(air) // period
    folded = air[len(air) - cycles * period:].reshape(cycles, period, len(legs)).mean(axis=0) > 0.5
    groups = [tuple(leg for leg, up in zip(legs, row) if up) for row in folded]
    lifts = ([i for i, g in enumerate(groups) if reference in g and reference not in groups[i - 1]]
             or [i for i, g in enumerate(groups) if g and not groups[i - 1]] or [0])
    start = lifts[0]
    return period, groups[start:] + groups[:start]


@dataclass(frozen=True)
class PhysicsReport:
    label: str
    cpg_duty: float  #: mean over legs
    contact_duty: float  #: mean over legs
    cpg_cycle: tuple[int, list[tuple[str, ...]]] | None  #: (period in updates, swing groups) of the commands
    contact_cycle: tuple[int, list[tuple[str, ...]]] | None  #: the same from the contacts
    agreement: float  #: share of (update, leg) with contact == CPG stance
    speed: float | None  #: m/s
    slip: float  #: m/s, mean horizontal speed of a foot in contact
    turn: float  #: rad, change of heading over the segment
    max_roll: float  #: rad
    max_pitch: float  #: rad
    fell_at: float | None  #: s, first row fallen
    min_margin: float  #: m
    unstable_time: float  #: s
    cost_of_transport: float | None  #: 1


def mjcf_mass(path: str | Path) -> float:
    """Total mass (kg) of an MJCF whose masses are all given as `mass` attributes of its geoms
    (models/mujoco_hexapod.xml); ValueError for one that sets a mass in a default class."""
    root = ET.parse(path).getroot()
    if any(g.get("mass") for d in root.iter("default") for g in d.findall("geom")):
        raise ValueError(f"{path}: a default class sets a geom mass; give each geom its mass")
    return sum(float(g.get("mass")) for g in root.find("worldbody").iter("geom") if g.get("mass"))


def plant_of(result: Result) -> str | None:
    """The instance holding a physical body (its kind's `physical`, fmi.kinds), if any."""
    for inst in result.scenario.instances.values():
        declaration = declaration_of(inst.model_name)
        if declaration is not None and declaration.kind_entry.physical:
            return inst.name
    return None


def physics_reports(result: Result, segments: list[SegmentReport]) -> list[PhysicsReport]:
    """One PhysicsReport per segment; [] when the run has no physical body or records too little."""
    body = plant_of(result)
    sig = find_signals(result)
    if body is None or not sig.contact or sig.update_period is None or result.rows < 2:
        return []
    mass = mjcf_mass(DATA / declaration_of(result.scenario.instances[body].model_name).mjcf)
    t = result.times()
    col = lambda name: result.column(f"{body}.{name}")  # noqa: E731
    legs = sig.legs
    contact = np.column_stack([result.column(c) for c in sig.contact]) > 0.5
    # update k's commands are shown from t = k * period on; its contacts are read at (k + 1/2) * period
    k, mid = update_rows(result, sig.update_period, sig.contact_offset)
    at_update = dict(zip(*update_rows(result, sig.update_period)))
    stance_cmd = np.column_stack([result.column(f"{sig.cpg}.extensor_{leg}") for leg in legs]) > 0.5
    feet = np.stack([np.column_stack([col(f"foot_x_{leg}"), col(f"foot_y_{leg}")]) for leg in legs], axis=1)
    yaw = np.unwrap(col("yaw"))
    fallen = (col("body_contact") > 0.5) | (np.abs(col("roll")) > FALL_TILT) | (np.abs(col("pitch")) > FALL_TILT)
    out = []
    for seg in segments:
        rows = np.flatnonzero((t >= seg.t0 - 1e-9) & (t < seg.t1 - 1e-9))
        if len(rows) < 2:
            continue
        updates = (k >= seg.first_update) & (k < seg.first_update + seg.updates)
        physical = contact[mid[updates]]
        commanded = stance_cmd[[at_update[int(u)] for u in k[updates]]]
        pairs = rows[:-1][contact[rows[:-1]].any(axis=1)]
        both = contact[pairs] & contact[pairs + 1]
        step = np.linalg.norm(feet[pairs + 1] - feet[pairs], axis=2)
        dt = (t[pairs + 1] - t[pairs])[:, None]
        slip = float((step * both).sum() / (dt * both).sum()) if both.any() else 0.0
        last = rows[-1] + 1 if rows[-1] + 1 < len(t) else rows[-1]
        distance = float(col("body_position")[last] - col("body_position")[rows[0]])
        energy = float(col("energy")[last] - col("energy")[rows[0]])
        fell = rows[fallen[rows]]
        margin = margin_summary(t, col("stability_margin"), seg.t0, seg.t1)
        steady = slice(len(physical) // 4, None)  # the last three quarters: past the transition
        out.append(PhysicsReport(
            seg.label, float(commanded.mean()) if commanded.size else float("nan"),
            float(contact[rows].mean()), cycle(~commanded[steady], legs, sig.reference_leg), cycle(~physical[steady], legs, sig.reference_leg),
            float((physical == commanded).mean()) if physical.size else float("nan"),
            seg.mean_speed, slip, float(yaw[last] - yaw[rows[0]]), float(np.abs(col("roll")[rows]).max()),
            float(np.abs(col("pitch")[rows]).max()), float(t[fell[0]]) if len(fell) else None, *margin,
            energy / (mass * G * distance) if distance > 0 else None))
    return out


def cycle_text(found: tuple[int, list[tuple[str, ...]]] | None) -> str:
    """'P upd: {a,b} {c} ...' (an update with no leg in the air as {})."""
    if found is None:
        return "-"
    period, groups = found
    return f"{period} upd: " + groups_text(groups)


#: Columns the physics tables of `obbcpg run` keep within, for a hexapod's segments.
TABLE_WIDTH = 100


def format_physics(reports: list[PhysicsReport]) -> str:
    """The physics tables `obbcpg run` prints under the gait table, each within TABLE_WIDTH
    columns for a hexapod (cycles of up to 6 updates): the duties and their agreement, the
    cycles of the commands and of the contacts (a line each), the body's motion."""
    duty = [["segment", "duty CPG", "duty contacts", "contact = command"]]
    cycles = [["segment", "of the", "cycle: period, legs in the air at each update"]]
    body = [["segment", "speed", "slip", "turn", "max roll", "max pitch", "fall", "min margin", "unstable", "cost of"],
            ["", "(m/s)", "(mm/s)", "(rad)", "(rad)", "(rad)", "", "(mm)", "(s)", "transport"]]
    for r in reports:
        duty.append([r.label, f"{r.cpg_duty:.3f}", f"{r.contact_duty:.3f}", f"{100 * r.agreement:.1f} %"])
        cycles += [[r.label, "commands", cycle_text(r.cpg_cycle)], ["", "contacts", cycle_text(r.contact_cycle)]]
        body.append([r.label, "-" if r.speed is None else f"{r.speed:.4f}", f"{1000 * r.slip:.2f}", f"{r.turn:+.2f}",
                     f"{r.max_roll:.3f}", f"{r.max_pitch:.3f}", "none" if r.fell_at is None else f"at {r.fell_at:g} s",
                     f"{1000 * r.min_margin:.2f}", f"{r.unstable_time:g}",
                     "-" if r.cost_of_transport is None else f"{r.cost_of_transport:.2f}"])
    lines = ["physics (docs/physics.md): duty of the CPG's commands and of the ground's contacts, contacts",
             "half-way through each update against the commands"]
    lines += _aligned(duty) + [""] + _aligned(cycles)
    lines += ["", "the body: slip of feet in contact, heading change, tilt, falls, stability, cost of transport"]
    return "\n".join(lines + _aligned(body))


def _aligned(rows: list[list[str]]) -> list[str]:
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in rows]
