"""Six one-joint insect legs and a body: the mechanics the CPG walks (LegDynamics.fmu).

Not from the paper, which stops at the neurons' outputs (Section III.C gives the
flexor/extensor roles): this module turns the flexor (swing, protractor) and extensor
(stance, retractor) commands of each leg into a hip angle, a foot contact and the
forward motion of the body, and its static stability margin (core.stability). Equations, units and the sources of the defaults
(the project ships models/legs.toml) are in docs/legs.md.

Per leg, with activations a_f, a_e, hip angle phi (rad, positive forward) and its rate w:

    tau_a da_f/dt = u_f - a_f,        tau_a da_e/dt = u_e - a_e
    J dw/dt = T_f a_f - T_e a_e - b w - k (phi - phi_0),    dphi/dt = w

with inelastic stops at angle_min and angle_max. The stance/swing phase latches on the
last rising edge of the commands. The body moves with the least-squares no-slip speed
of the stance feet, v = mean over stance legs of (-L cos(phi) w).

The linear part is integrated exactly (matrix exponential) over a fixed internal step;
limits, latch and body are applied between internal steps, so a run does not depend on
the communication step as long as it is a multiple of the internal step.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import stability
from .files import read_toml
from .params import as_number

#: Leg names: left front, middle, hind; right front, middle, hind.
LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")
#: Command (input) names, flexors then extensors, each in LEGS order.
COMMANDS = tuple(f"flexor_{leg}" for leg in LEGS) + tuple(f"extensor_{leg}" for leg in LEGS)
#: Output names: angles, foot contacts (each in LEGS order), the body's speed and position, and
#: its static stability margin (core.stability).
OUTPUTS = tuple(f"angle_{leg}" for leg in LEGS) + tuple(f"contact_{leg}" for leg in LEGS) + (
    "body_velocity", "body_position", "stability_margin")
#: Relative tolerance on "the communication step is a whole number of internal steps".
STEP_TOLERANCE = 1e-9
#: The twelve commands as the bytes of their doubles (what a step compares with the last step's).
_COMMAND_BYTES = struct.Struct(f"{len(COMMANDS)}d").pack

#: Parameter -> unit, in the order of LegParams.
UNITS = {
    "leg_length": "m",
    "inertia": "kg.m2",
    "damping": "N.m.s/rad",
    "stiffness": "N.m/rad",
    "neutral_angle": "rad",
    "angle_min": "rad",
    "angle_max": "rad",
    "protractor_torque": "N.m",
    "retractor_torque": "N.m",
    "activation_time_constant": "s",
    "command_threshold": "1",
    "internal_step": "s",
    "hip_x_front": "m",
    "hip_x_middle": "m",
    "hip_x_hind": "m",
    "hip_y": "m",
    "com_x": "m",
}
#: Parameter -> what it is (one line; the reasoning behind each default is in the file's `source`).
MEANINGS = {
    "leg_length": "hip-to-foot distance in the horizontal plane (lever of the foot)",
    "inertia": "moment of inertia of a leg about its hip",
    "damping": "viscous damping of the hip joint",
    "stiffness": "passive stiffness of the hip joint about neutral_angle",
    "neutral_angle": "rest angle of the hip with both muscles off (positive = forward)",
    "angle_min": "rear (retraction) joint limit",
    "angle_max": "front (protraction) joint limit",
    "protractor_torque": "hip torque of the fully activated protractor (flexor command 1)",
    "retractor_torque": "hip torque of the fully activated retractor (extensor command 1)",
    "activation_time_constant": "first-order activation time constant of both muscles",
    "command_threshold": "a command above it is on; the phase latches on off-to-on edges",
    "internal_step": "fixed internal integration step; communication steps must be multiples of it",
    "hip_x_front": "forward position of the front legs' hips (L1, R1), body frame, from the middle hips",
    "hip_x_middle": "forward position of the middle legs' hips (L2, R2), body frame",
    "hip_x_hind": "forward position of the hind legs' hips (L3, R3), body frame",
    "hip_y": "sideways distance of every hip from the body axis",
    "com_x": "forward position of the centre of mass, body frame (on the body axis)",
}
#: Physical parameters that must be > 0.
POSITIVE = ("leg_length", "inertia", "damping", "stiffness", "protractor_torque",
            "retractor_torque", "activation_time_constant", "internal_step", "hip_y")
#: The geometry: lengths at most MAX_LENGTH in magnitude, so the support polygon's arithmetic stays finite.
LENGTHS = ("leg_length", "hip_x_front", "hip_x_middle", "hip_x_hind", "hip_y", "com_x")
MAX_LENGTH = 1e150  #: m
#: The rates of the linear system (see discretise) times internal_step, by what they are: each must be
#: finite, else the leg model is not.
RATES = {
    "1 / activation_time_constant": lambda p: 1 / p.activation_time_constant * p.internal_step,
    "protractor_torque / inertia": lambda p: p.protractor_torque / p.inertia * p.internal_step,
    "retractor_torque / inertia": lambda p: p.retractor_torque / p.inertia * p.internal_step,
    "stiffness / inertia": lambda p: p.stiffness / p.inertia * p.internal_step,
    "damping / inertia": lambda p: p.damping / p.inertia * p.internal_step,
    "stiffness * neutral_angle / inertia": lambda p: p.stiffness * p.neutral_angle / p.inertia * p.internal_step,
}
#: The rows of a leg's state, for messages.
STATE_NAMES = ("flexor activation", "extensor activation", "angle", "angular velocity")


def check_parameter(name: str, value: object) -> float:
    """Return one parameter as a float, or raise ValueError naming it (finite; > 0 if physical)."""
    if name not in UNITS:
        raise ValueError(f"unknown leg parameter {name!r} (known: {', '.join(UNITS)})")
    number = as_number(value, "{name} = {value!r}: must be a number in {unit}", name=name, unit=UNITS[name])
    if not math.isfinite(number):
        raise ValueError(f"{name} = {value!r}: must be finite")
    if name in POSITIVE and number <= 0:
        raise ValueError(f"{name} = {value!r}: a physical parameter must be > 0 ({UNITS[name]})")
    if name == "command_threshold" and not 0 < number < 1:
        raise ValueError(f"{name} = {value!r}: must lie strictly between 0 and 1")
    if name in LENGTHS and not abs(number) <= MAX_LENGTH:
        raise ValueError(f"{name} = {value!r}: a length must be at most 1e+150 m in magnitude")
    return number


@dataclass(frozen=True)
class LegParams:
    """Parameters shared by the six legs, SI units (see UNITS); validated on construction."""

    leg_length: float
    inertia: float
    damping: float
    stiffness: float
    neutral_angle: float
    angle_min: float
    angle_max: float
    protractor_torque: float
    retractor_torque: float
    activation_time_constant: float
    command_threshold: float
    internal_step: float
    hip_x_front: float
    hip_x_middle: float
    hip_x_hind: float
    hip_y: float
    com_x: float

    def __post_init__(self):
        for field in fields(self):
            object.__setattr__(self, field.name, check_parameter(field.name, getattr(self, field.name)))
        if not self.angle_min < self.neutral_angle < self.angle_max:
            raise ValueError(
                f"angle_min = {self.angle_min}, neutral_angle = {self.neutral_angle}, angle_max = "
                f"{self.angle_max}: need angle_min < neutral_angle < angle_max (rad)"
            )
        if not self.hip_x_hind < self.hip_x_middle < self.hip_x_front:
            raise ValueError(
                f"hip_x_hind = {self.hip_x_hind}, hip_x_middle = {self.hip_x_middle}, hip_x_front = "
                f"{self.hip_x_front}: need hip_x_hind < hip_x_middle < hip_x_front (m)"
            )
        for what, rate in RATES.items():
            value = rate(self)
            if not math.isfinite(value):
                raise ValueError(f"{what} * internal_step = {value!r}: the leg model is not finite with these parameters")

    def replace(self, **changes: float) -> "LegParams":
        """A copy with some parameters changed (validated again)."""
        unknown = set(changes) - set(UNITS)
        if unknown:
            check_parameter(sorted(unknown)[0], 0.0)
        return replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in UNITS}

    def time_constants(self) -> tuple[float, float, float]:
        """(activation, slow mechanical, fast mechanical) time constants in s, for a free leg.

        The joint's poles are the roots of J s^2 + b s + k = 0; for an underdamped joint the
        two mechanical values are both 1 / (decay rate) = 2 J / b.
        """
        J, b, k = self.inertia, self.damping, self.stiffness
        disc = b * b - 4 * J * k
        if disc <= 0:
            return self.activation_time_constant, 2 * J / b, 2 * J / b
        root = math.sqrt(disc)
        # 2J / (b - root) written as (b + root) / (2k) to avoid cancellation when J is tiny.
        return self.activation_time_constant, (b + root) / (2 * k), 2 * J / (b + root)


def load_leg_params(path: str | Path) -> LegParams:
    """Read a parameter file (format of models/legs.toml); errors name the file and entry."""
    path = Path(path)
    data = read_toml(path, "leg parameter")
    table = data.get("parameters")
    if not isinstance(table, dict):
        raise ValueError(f"{path}: no [parameters] table")
    values = {}
    for name, entry in table.items():
        where = f"{path}: [parameters.{name}]"
        if name not in UNITS:
            raise ValueError(f"{where}: unknown parameter (known: {', '.join(UNITS)})")
        if not isinstance(entry, dict) or "value" not in entry:
            raise ValueError(f"{where}: needs value, unit and source")
        if entry.get("unit") != UNITS[name]:
            raise ValueError(f"{where} unit = {entry.get('unit')!r}: must be {UNITS[name]!r}")
        if not isinstance(entry.get("source"), str) or not entry["source"].strip():
            raise ValueError(f"{where}: source must say where the value comes from")
        try:
            values[name] = check_parameter(name, entry["value"])
        except ValueError as error:
            raise ValueError(f"{where} value: {error}") from None
    missing = [name for name in UNITS if name not in values]
    if missing:
        raise ValueError(f"{path}: missing [parameters.{missing[0]}]")
    try:
        return LegParams(**values)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None


def parameter_sources(path: str | Path) -> dict[str, str]:
    """Parameter -> its documented source (the `source` text of the parameter file)."""
    load_leg_params(path)
    return {name: entry["source"] for name, entry in read_toml(path, "leg parameter")["parameters"].items()}


def _expm(matrix: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a Taylor series (accurate to ~1e-15)."""
    norm = np.linalg.norm(matrix, 1)
    squarings = max(0, int(math.ceil(math.log2(norm / 0.25)))) if norm > 0.25 else 0
    scaled = matrix / 2.0**squarings
    result = np.eye(len(matrix))
    term = np.eye(len(matrix))
    for order in range(1, 20):
        term = term @ scaled / order
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


def discretise(params: LegParams) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold step of one free leg: x' = Phi x + Gamma [u_f, u_e, 1].

    x = [a_f, a_e, phi, w]; the commands are held constant over the internal step.
    """
    p = params
    tau, J = p.activation_time_constant, p.inertia
    A = np.zeros((7, 7))
    A[0, 0] = A[1, 1] = -1 / tau
    A[0, 4] = A[1, 5] = 1 / tau
    A[2, 3] = 1.0
    A[3, 0] = p.protractor_torque / J
    A[3, 1] = -p.retractor_torque / J
    A[3, 2] = -p.stiffness / J
    A[3, 3] = -p.damping / J
    A[3, 6] = p.stiffness * p.neutral_angle / J
    with np.errstate(all="ignore"):  # a model that is not finite is refused by LegModel
        step = _expm(A * p.internal_step)
    return step[:4, :4].copy(), step[:4, 4:].copy()


@dataclass(frozen=True)
class LegTrace:
    """A recorded run: rows are the times in `time` (s); leg columns in LEGS order."""

    time: np.ndarray           #: (n,) s
    angle: np.ndarray          #: (n, 6) rad, positive forward
    contact: np.ndarray        #: (n, 6) 1.0 stance, 0.0 swing
    body_velocity: np.ndarray  #: (n,) m/s
    body_position: np.ndarray  #: (n,) m
    stability_margin: np.ndarray  #: (n,) m, > 0 statically stable (core.stability)

    def mean_velocity(self, start: float = 0.0) -> float:
        """Mean body speed (m/s) from time `start` to the end: distance over time."""
        i = int(np.searchsorted(self.time, start - 1e-12))
        return float((self.body_position[-1] - self.body_position[i]) / (self.time[-1] - self.time[i]))


def command_values(t: float, commands: Mapping[str, float]) -> list[float]:
    """The muscle commands in COMMANDS order; ValueError naming a missing, unknown, non-numeric or
    out-of-range one (each must be a finite number in [0, 1]) and t (s)."""
    if len(commands) == len(COMMANDS):  # the usual case first: every command, each a float in [0, 1]
        values = [commands.get(name) for name in COMMANDS]
        if all(isinstance(value, float) and 0.0 <= value <= 1.0 for value in values):
            return values
    unknown = sorted(set(commands) - set(COMMANDS))
    if unknown:
        raise ValueError(f"unknown command {unknown[0]!r} at t = {t} s (known: flexor_<leg>, extensor_<leg>)")
    values = []
    for name in COMMANDS:
        if name not in commands:
            raise ValueError(f"command {name} missing at t = {t} s")
        value = commands[name]
        number = as_number(value, "{name} = {value!r} at t = {t} s: a muscle command must be a number in [0, 1]",
                           name=name, t=t)
        if not math.isfinite(number):
            raise ValueError(f"{name} = {number} at t = {t} s: a muscle command must be finite, in [0, 1]")
        if not 0.0 <= number <= 1.0:
            raise ValueError(f"{name} = {number} at t = {t} s: a muscle command must lie in [0, 1] (no saturation)")
        values.append(number)
    return values


def whole_steps(h: float, dt: float, name: str) -> int:
    """round(h / dt): how many fixed steps of `dt` s (the parameter `name`) one communication step
    of h s makes; ValueError when h is not a positive multiple of dt (within STEP_TOLERANCE)."""
    if type(h) is not float:  # an FMI master passes floats: no call on the usual path
        h = as_number(h, "communication step h = {value!r}: must be a number of seconds")
    if not math.isfinite(h) or h <= 0:
        raise ValueError(f"communication step h = {h} s: must be finite and > 0")
    n = round(h / dt)
    if n < 1 or abs(n * dt - h) > STEP_TOLERANCE * h:
        raise ValueError(
            f"communication step h = {h} s: not a multiple of {name} = {dt} s "
            f"(within a relative {STEP_TOLERANCE})"
        )
    return n


class LegModel:
    """Six identical legs and a body, stepped by `step(t, h, commands)`: a core.body.Body.

    Starts at t = start_time (s) standing: all feet down (stance), angles neutral, muscles
    relaxed, no command on (so the first command above threshold is a rising edge).
    """

    @classmethod
    def build(cls, parameters: Mapping[str, Any], files: Mapping[str, Path], start_time: float) -> LegModel:
        """The leg model of LegDynamics' parameters (one per entry of UNITS) from `start_time` (s)."""
        return cls(LegParams(**{name: parameters[name] for name in UNITS}), start_time)

    def __init__(self, params: LegParams, start_time: float = 0.0):
        if not isinstance(params, LegParams):
            raise TypeError("LegModel(params): params must be a LegParams (see load_leg_params)")
        if isinstance(start_time, bool) or not isinstance(start_time, (int, float)) or not math.isfinite(start_time):
            raise ValueError(f"start_time = {start_time!r}: must be a finite number of seconds")
        self.params = params
        self.start_time = float(start_time)            #: s
        self._phi, self._gamma = discretise(params)
        self._input = np.ones((3, len(LEGS)))  #: [u_f; u_e; 1] of the step in progress
        self.steps = 0                                  #: internal steps taken since start_time
        #: [flexor activation, extensor activation, angle (rad), angular velocity (rad/s)] x legs
        self._x = np.zeros((4, len(LEGS)))
        self._x[2] = params.neutral_angle
        self.stance = np.ones(len(LEGS), dtype=bool)    #: latched phase, True = foot down (replaced, never changed)
        self._support_of: np.ndarray | None = None      #: the stance array `_support` was worked out for
        #: the commands of the last step (as bytes) and their drive (gamma [u_f; u_e; 1]); None after a restore
        self._commands: bytes | None = None
        self._hip_rows = stability.hip_rows(params, LEGS)
        self.command_on = np.zeros((2, len(LEGS)), dtype=bool)  #: [flexor, extensor] above threshold
        self.body_position = 0.0                        #: m
        if not (np.isfinite(self._phi).all() and np.isfinite(self._gamma).all()):
            raise ValueError(f"internal_step = {params.internal_step!r}: the leg model discretised over it is not finite")
        self._check_finite("at the start")

    def _check_finite(self, when: str, state_finite: bool | None = None) -> None:
        """ValueError naming the first state variable, then body output, that is not finite; else
        the body outputs are kept for outputs() (every change of the state ends here).
        `state_finite`: np.isfinite(state).all(), when the caller has it already."""
        if np.isfinite(self._x).all() if state_finite is None else state_finite:
            body = (self.body_velocity, float(self.body_position), self.stability_margin)
            if not (math.isfinite(body[0]) and math.isfinite(body[1]) and math.isfinite(body[2])):
                name, value = next((n, v) for n, v in zip(OUTPUTS[-3:], body) if not math.isfinite(v))
                raise ValueError(f"{name} = {value!r} {when}: the leg model does not stay finite")
            self._body = body
            return
        for row, what in zip(self._x.tolist(), STATE_NAMES):
            for leg, value in zip(LEGS, row):
                if not math.isfinite(value):
                    raise ValueError(f"{what} of {leg} = {value!r} {when}: the leg model does not stay finite")

    @property
    def activation(self) -> np.ndarray:
        """[flexor, extensor] muscle activations (2, 6), in [0, 1]."""
        return self._x[:2]

    @property
    def angle(self) -> np.ndarray:
        """Hip angles (rad, positive forward), LEGS order."""
        return self._x[2]

    @property
    def angular_velocity(self) -> np.ndarray:
        """Hip angular velocities (rad/s), LEGS order."""
        return self._x[3]

    @property
    def time(self) -> float:
        """Model time (s): start_time plus internal steps taken times the internal step."""
        return self.start_time + self.steps * self.params.internal_step

    def _support(self) -> tuple[list[bool], int, np.ndarray, list[float]]:
        """(stance as a list, number of feet down, each leg's share -stance L / count of the body's
        advance, the contact outputs), worked out once per stance array (the phases change only at a
        latch)."""
        if self._support_of is not self.stance:
            stance = self.stance.tolist()
            count = stance.count(True)
            share = self.stance * (-self.params.leg_length / count) if count else np.zeros(len(LEGS))
            self._support_cache = stance, count, share, [1.0 if c else 0.0 for c in stance]
            self._support_of = self.stance
        return self._support_cache

    @property
    def body_velocity(self) -> float:
        """Forward body speed (m/s): mean over stance legs of -L cos(phi) w; 0 with no foot down."""
        count = self._support()[1]
        if not count:
            return 0.0
        x = self._x
        foot = -self.params.leg_length * np.cos(x[2]) * x[3]
        return float(np.add.reduce(foot[self.stance]) / count)  # the mean, as ndarray.mean computes it

    @property
    def stability_margin(self) -> float:
        """Static stability margin (m): signed distance of the centre of mass to the support polygon."""
        return stability.stability_margin(self.params, LEGS, self._x[2].tolist(), self._support()[0], self._hip_rows)

    def body_outputs(self) -> tuple[float, float, float]:
        """(body_velocity (m/s), body_position (m), stability_margin (m)) of the current state, as
        worked out and checked finite when it was reached."""
        return self._body

    def outputs(self) -> dict[str, float]:
        """The FMU outputs by name (OUTPUTS): angle_<leg> (rad), contact_<leg>, body_velocity, body_position (m),
        stability_margin (m)."""
        return dict(zip(OUTPUTS, self._x[2].tolist() + self._support()[3] + list(self._body)))

    def check_commands(self, t: float, commands: Mapping[str, float]) -> np.ndarray:
        """The commands as a (2, 6) array [flexor, extensor]; ValueError naming a bad one and t."""
        return np.array(command_values(t, commands)).reshape(2, len(LEGS))

    def internal_steps(self, h: float) -> int:
        """round(h / internal_step), or ValueError when h is not a positive multiple of it."""
        return whole_steps(h, self.params.internal_step, "internal_step")

    def step(self, t: float, h: float, commands: Mapping[str, float]) -> None:
        """Advance from t to t + h (s) with the commands held constant; refuses bad input unchanged.

        `t` must be the model time (after a set_state, the time of that state).
        """
        n = self.internal_steps(h)
        at = t if type(t) is float else as_number(t, "t = {value!r}: must be a number of seconds")
        if not abs(at - self.time) <= STEP_TOLERANCE * max(abs(at), h):
            raise ValueError(f"t = {t} s: the model is at t = {self.time} s (restore a state to go back)")
        u = command_values(t, commands)
        before = self._x, self.steps, self.stance, self.command_on, self.body_position  # replaced, never changed
        key = _COMMAND_BYTES(*u)  # bit for bit: -0.0 is not 0.0 to the drive
        if key != self._commands:  # the same commands as the last step's have no edge and the same drive
            self._latch(u)
            self._input[:2].flat = u  # [u_f; u_e; 1]
            self._drive = self._gamma.dot(self._input)  # ndarray.dot: the same BLAS product as @, less overhead
            self._commands = key
        drive = self._drive
        x, advance, limit = self._x, self._phi.dot, self._limit
        lowest, highest = self.params.angle_min, self.params.angle_max
        angles = x[2].tolist()  # the six angles after each internal step, one after the other (for the body)
        for _ in range(n):
            x = advance(x)
            x += drive
            row = x[2].tolist()
            if min(row) < lowest or max(row) > highest:
                limit(x, row)
            angles += row
        self._x = x
        self.steps += n
        finite = bool(np.isfinite(x).all())
        if finite:  # else refused below; sin of a finite angle warns of nothing
            self._advance_body(angles, n)
        try:
            self._check_finite(f"after the step from t = {at!r} s", finite)
        except ValueError:
            self._x, self.steps, self.stance, self.command_on, self.body_position = before
            self._commands = None
            raise

    def _advance_body(self, angles: list[float], n: int) -> None:
        """Body position over n internal steps with the stance set fixed: each step adds the mean over
        stance legs of -L (sin phi(t+dt) - sin phi(t)), from the angles before and after each step."""
        count, share = self._support()[1:3]
        if not count:
            return
        sines = np.sin(angles).reshape(n + 1, len(LEGS))
        position = self.body_position
        # vecdot takes each row's dot product with the kernel of `share @ row`: the same sums.
        for advance in np.vecdot(sines[1:] - sines[:-1], share).tolist():
            position += advance
        self.body_position = position

    def _latch(self, u: list[float]) -> None:
        """Swing on a flexor rising edge (also when the extensor rises too, as `gait.latch` counts
        co-firing), stance on an extensor rising edge alone; no edge: keep the phase.
        `u`: the commands in COMMANDS order."""
        threshold = self.params.command_threshold
        on = [value > threshold for value in u]
        was = self.command_on.ravel().tolist()
        if on == was:  # no command switched on or off: no edge
            return
        stance = self.stance.tolist()
        legs = len(LEGS)
        for leg in range(legs):
            if on[leg] and not was[leg]:  # flexor rising
                stance[leg] = False
            elif on[legs + leg] and not was[legs + leg]:  # extensor rising
                stance[leg] = True
        self.stance = np.array(stance)
        self.command_on = np.array(on).reshape(2, len(LEGS))

    def _limit(self, x: np.ndarray, angles: list[float]) -> None:
        """Inelastic joint stops, in place on x and on `angles` (x[2] as a list): an angle beyond a
        limit is put on it, a velocity pointing outwards is set to 0. Only the legs past a stop are
        touched (usually one or two: this runs in most internal steps)."""
        lowest, highest = self.params.angle_min, self.params.angle_max
        angle_of, velocity = x[2], x[3]
        for leg, angle in enumerate(angles):
            if angle < lowest:
                angles[leg] = angle_of[leg] = lowest
                if velocity[leg] < 0:
                    velocity[leg] = 0.0
            elif angle > highest:
                angles[leg] = angle_of[leg] = highest
                if velocity[leg] > 0:
                    velocity[leg] = 0.0

    def get_state(self) -> dict:
        """Everything that determines the future, as plain JSON-able values."""
        return {
            "start_time": self.start_time,
            "steps": self.steps,
            "activation": self.activation.tolist(),
            "angle": self.angle.tolist(),
            "angular_velocity": self.angular_velocity.tolist(),
            "stance": self.stance.tolist(),
            "command_on": self.command_on.tolist(),
            "body_position": self.body_position,
        }

    def set_state(self, state: Mapping) -> None:
        """Restore a state from get_state (of a model with the same parameters), checked in full
        first: finite numbers, 0 <= steps <= 2**53, angles within the limits, booleans that are
        booleans, the outputs finite. ValueError naming what is not, nothing changed."""
        try:
            start_time = float(state["start_time"])
            steps = int(state["steps"])
            activation = np.array(state["activation"], dtype=float).reshape(2, len(LEGS))
            angle = np.array(state["angle"], dtype=float).reshape(len(LEGS))
            velocity = np.array(state["angular_velocity"], dtype=float).reshape(len(LEGS))
            stance = np.array(state["stance"], dtype=bool).reshape(len(LEGS))
            command_on = np.array(state["command_on"], dtype=bool).reshape(2, len(LEGS))
            position = float(state["body_position"])
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"leg model state: malformed ({error})") from None
        flags = list(np.ravel(state["stance"])) + list(np.ravel(state["command_on"]))
        x = np.vstack([activation, angle, velocity])
        if type(state["steps"]) is not int or not 0 <= steps <= 2**53 or not math.isfinite(start_time):
            raise ValueError(f"leg model state: start_time = {start_time!r}, steps = {steps!r}")
        if not (np.isfinite(x).all() and math.isfinite(position)):
            raise ValueError("leg model state: a number is not finite")
        if not ((angle >= self.params.angle_min) & (angle <= self.params.angle_max)).all():
            raise ValueError("leg model state: an angle outside angle_min..angle_max")
        if any(type(flag) not in (bool, np.bool_) for flag in flags):
            raise ValueError("leg model state: stance and command flags must be booleans")
        before = self.start_time, self.steps, self.stance, self.command_on, self._x, self.body_position
        self.start_time, self.steps, self.stance, self.command_on = start_time, steps, stance, command_on
        self._x = x
        self.body_position = position
        self._commands = None
        try:
            self._check_finite("in the state")
        except ValueError:
            self.start_time, self.steps, self.stance, self.command_on, self._x, self.body_position = before
            raise

def drive(model: LegModel, flexor: np.ndarray, extensor: np.ndarray, hold: float,
          comm_step: float | None = None) -> LegTrace:
    """Drive `model` with command rows held `hold` s each; record after every `comm_step` s.

    `flexor[k, leg]`, `extensor[k, leg]` (legs in LEGS order) are in force over
    [t0 + k hold, t0 + (k+1) hold), t0 the model time: the timing of the CPG FMUs'
    outputs with hold = update_period. `comm_step` defaults to the internal step and
    must divide `hold`. The first record is the state before any step.
    """
    flexor, extensor = np.asarray(flexor, dtype=float), np.asarray(extensor, dtype=float)
    if flexor.shape != extensor.shape or flexor.ndim != 2 or flexor.shape[1] != len(LEGS):
        raise ValueError(f"flexor {flexor.shape} and extensor {extensor.shape}: need two (updates, 6) arrays")
    comm_step = model.params.internal_step if comm_step is None else comm_step
    per_hold = round(hold / comm_step)
    if per_hold < 1 or abs(per_hold * comm_step - hold) > STEP_TOLERANCE * hold:
        raise ValueError(f"hold = {hold} s: not a multiple of the communication step {comm_step} s")
    rows = len(flexor) * per_hold + 1
    time, velocity, position, margin = np.empty(rows), np.empty(rows), np.empty(rows), np.empty(rows)
    angle, contact = np.empty((rows, len(LEGS))), np.empty((rows, len(LEGS)))
    t0 = model.time

    def record(i):
        time[i] = model.time
        velocity[i], position[i], margin[i] = model.body_outputs()
        angle[i], contact[i] = model.angle, model.stance

    record(0)
    for k in range(len(flexor)):
        commands = dict(zip(COMMANDS, np.concatenate([flexor[k], extensor[k]])))
        for j in range(per_hold):
            i = k * per_hold + j
            model.step(t0 + i * comm_step, comm_step, commands)
            record(i + 1)
    return LegTrace(time, angle, contact, velocity, position, margin)
