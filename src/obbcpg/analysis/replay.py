"""A recorded hexapod run, frame by frame: what `obbcpg animate` draws (plot/animate.py).

From a result's columns (time, the CPG's flexor/extensor outputs and r_*_eff, the legs'
angles, contacts and stability margin) and its scenario. The CPG's potentials are not
recorded, so the network's state is recomputed: the exact network core from the
scenario's preset, with the reversibilities the result shows in force at each update;
its firing must equal the recorded outputs at every update (ValueError otherwise: the
result is not a run of that scenario). The potentials are shown as the SMER engine
would hold them (analysis.smerlink.potentials_to_held): whole numbers while the state
lies on the SMER lattice, fractions after a transition leaves it off.

Update k's outputs are shown from t = k * update_period (within a relative 1e-9) until the next.
A physical body (MujocoHexapod) also gives each frame its pose: the feet and the centre of
mass in the world (m) and the body's roll, pitch and yaw (rad), as recorded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Mapping, Sequence

import numpy as np

from ..core.legs import LEGS, UNITS, LegParams, load_leg_params
from ..core.network import NetworkModel
from ..core.simulate import simulate
from ..core.timing import TIME_TOLERANCE
from ..cosim.system import Scenario
from ..fmi.catalog import declaration_of, network_of
from ..fmi.kinds import BODY
from ..paths import DATA, LEG_PARAMS
from .smerlink import potentials_to_held


@dataclass(frozen=True)
class Frame:
    """What one picture shows, at time t (s)."""

    t: float
    update: int  #: the CPG update whose outputs are shown
    angles: tuple[float, ...]  #: hip angles (rad), LEGS order
    stance: tuple[bool, ...]  #: foot down, LEGS order
    margin: float  #: stability margin (m)
    firing: frozenset[str]  #: neurons firing at `update`
    held: tuple[tuple[Fraction, Fraction], ...]  #: SMER resources (held by a, by b) per edge
    reversibilities: tuple[int, ...]  #: per neuron, in force at `update`
    segment: str  #: label of the schedule segment
    since_transition: float | None  #: s since the last schedule entry (None before the first)
    pose: "Pose | None" = None  #: a physical body's pose, None for the leg model


@dataclass(frozen=True)
class Pose:
    """A physical body at one frame, world frame (x forward at the start, z up), m and rad."""

    feet: tuple[tuple[float, float, float], ...]  #: foot centres, LEGS order
    com: tuple[float, float, float]  #: the whole body's centre of mass
    roll: float
    pitch: float
    yaw: float


@dataclass(frozen=True)
class Replay:
    network: NetworkModel
    params: LegParams  #: the legs' parameters (geometry for the body picture)
    frames: list[Frame]


def _instances(scenario: Scenario) -> tuple[str, str]:
    """(network CPG instance, legs instance), or ValueError."""
    cpg = next((n for n, i in scenario.instances.items() if network_of(i.model_name) is not None), None)
    legs = next((n for n, i in scenario.instances.items()
                 if (d := declaration_of(i.model_name)) is not None and d.kind_entry.role == BODY), None)
    if cpg is None or legs is None:
        raise ValueError(f"{scenario.path}: an animation needs a network CPG and a body (LegDynamics or "
                         f"MujocoHexapod) instance")
    return cpg, legs


def _leg_params(scenario: Scenario, legs: str) -> LegParams:
    """The leg model's parameters (the physical body shares its geometry: models/mujoco_hexapod.xml)."""
    inst = scenario.instances[legs]
    declaration = declaration_of(inst.model_name)
    params = load_leg_params(DATA / declaration.leg_parameters if declaration.leg_parameters else LEG_PARAMS)
    overrides = {v.name: value for v, value in inst.parameters if v.name in UNITS}
    return params.replace(**overrides) if overrides else params


def replay(scenario: Scenario, time: np.ndarray, columns: Mapping[str, np.ndarray],
           frame_times: Sequence[float]) -> Replay:
    """The frames at `frame_times` (s) of a result of `scenario` (columns by `instance.variable`)."""
    cpg, legs = _instances(scenario)
    inst = scenario.instances[cpg]
    net = network_of(inst.model_name)

    def column(name: str) -> np.ndarray:
        if name not in columns:
            raise ValueError(f"the result has no column {name!r}; record {cpg}.* and {legs}.* to animate it")
        return np.asarray(columns[name], dtype=float)

    def parameter(name: str):
        return inst.start_value(inst.variables[name])

    period = inst.update_period
    last = math.floor(time[-1] / period + TIME_TOLERANCE)
    rows = np.searchsorted(time, np.arange(last + 1) * period * (1 + TIME_TOLERANCE) + TIME_TOLERANCE * period,
                           side="right") - 1
    groups = {g: column(f"{cpg}.r_{g}_eff")[rows] for g in ("flexor", "extensor")}
    for g, values in groups.items():
        bad = np.flatnonzero((values != np.round(values)) | (values < 1))
        if len(bad):
            row = int(rows[bad[0]])
            raise ValueError(f"data row {row + 1} (t = {time[row]:g} s): {cpg}.r_{g}_eff = {float(values[bad[0]])!r}: a "
                             f"reversibility is a whole number >= 1")
    r0 = net.reversibilities({g: int(values[0]) for g, values in groups.items()})
    transitions, previous = {}, r0
    for k in range(1, last + 1):
        r = net.reversibilities({g: int(values[k]) for g, values in groups.items()})
        if r != previous:
            transitions[k] = previous = r
    trace = simulate(net.topology, r0, net.preset(parameter("gait")).potentials, last, transitions, exact=True)
    swing, stance = net.leg_arrays(trace.v)
    for n, leg in enumerate(net.legs):
        for kind, expected in (("flexor", swing[:, n]), ("extensor", stance[:, n])):
            recorded = column(f"{cpg}.{kind}_{leg}")[rows] > 0.5
            bad = np.flatnonzero(recorded != expected)
            if len(bad):
                raise ValueError(f"{cpg}.{kind}_{leg} at t = {bad[0] * period:g} s is {int(recorded[bad[0]])}, the "
                                 f"exact network of {scenario.path} gives {int(expected[bad[0]])}: not a run of it")
    cuts = [(c.time, c.label or f"t = {c.time:g} s") for c in scenario.schedule]
    angle = np.column_stack([column(f"{legs}.angle_{leg}") for leg in LEGS])
    contact = np.column_stack([column(f"{legs}.contact_{leg}") for leg in LEGS]) > 0.5
    margin = column(f"{legs}.stability_margin")
    physical = declaration_of(scenario.instances[legs].model_name).kind_entry.physical
    if physical:
        feet = np.stack([np.column_stack([column(f"{legs}.foot_{a}_{leg}") for a in "xyz"]) for leg in LEGS], axis=1)
        com = np.column_stack([column(f"{legs}.body_{a}") for a in "xyz"])
        tilt = np.column_stack([column(f"{legs}.{a}") for a in ("roll", "pitch", "yaw")])
    neurons = net.topology.neurons
    frames = []
    for t in frame_times:
        row = int(np.searchsorted(time, t + TIME_TOLERANCE * max(1.0, abs(t)), side="right")) - 1
        k = min(last, math.floor(t / period + TIME_TOLERANCE))
        past = [(c, label) for c, label in cuts if c <= t + TIME_TOLERANCE]
        frames.append(Frame(
            float(t), k, tuple(angle[row].tolist()), tuple(contact[row].tolist()), float(margin[row]),
            frozenset(n for n, fires in zip(neurons, trace.v[k]) if fires),
            tuple(potentials_to_held(net.topology, trace.r[k], trace.exact_M[k])),
            tuple(int(r) for r in trace.r[k]),
            past[-1][1] if past else "start", t - past[-1][0] if past else None,
            Pose(tuple(map(tuple, feet[row].tolist())), tuple(com[row].tolist()), *tilt[row].tolist())
            if physical else None))
    return Replay(net, _leg_params(scenario, legs), frames)


def default_windows(scenario: Scenario) -> list[tuple[float, float]]:
    """What to animate by default (s): the first 2 s, and 1.5 s before to 3.5 s after each schedule entry."""
    windows = [(scenario.start, min(scenario.stop, scenario.start + 2.0))]
    for entry in scenario.schedule:
        windows.append((max(scenario.start, entry.time - 1.5), min(scenario.stop, entry.time + 3.5)))
    return windows


def frame_times(windows: Sequence[tuple[float, float]], frame_step: float) -> list[float]:
    """Times (s) every `frame_step` in each window [t0, t1), rounded to the microsecond."""
    times = []
    for t0, t1 in windows:
        n = int(math.floor((t1 - t0) / frame_step + 1e-9))
        times += [round(t0 + i * frame_step, 6) for i in range(n)]
    return times
