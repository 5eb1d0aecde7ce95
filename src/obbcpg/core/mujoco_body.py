"""A physical hexapod in MuJoCo, driven by the CPG's flexor/extensor commands (MujocoHexapod.fmu).

The body is an MJCF file (models/mujoco_hexapod.xml: geometry, masses, joints, muscles, units
and sources). Per leg the flexor command is the control of the protractor and the levator
(swing: lift and protract), the extensor command that of the retractor and the depressor
(stance: lower and retract); MuJoCo integrates their first-order activations, the joints,
the free body and the contacts with the floor. One communication step of h s is
round(h / physics_step) calls of mj_step with the commands held; after the last one,
mj_fwdPosition brings positions, centre of mass and contacts to the end of the step (it
leaves the state and the solver's warm start untouched). Outputs (docs/physics.md):

- contact_<leg>: 1.0 when foot <leg> has a contact with the floor at the end of the step;
- angle_<leg>, lift_<leg> (rad): the leg's yaw (protraction) and lift (levation) hinges;
- foot_{x,y,z}_<leg> (m): the foot's centre; body_{x,y,z} (m): the whole hexapod's centre
  of mass; body_position (m): the distance walked forward, the sum over steps of the centre
  of mass's displacement along the body's heading at the step's end (cos yaw, sin yaw);
  body_velocity (m/s): the last step's share of it divided by h;
- roll, pitch, yaw (rad): Z-Y-X Euler angles of the body's orientation quaternion;
- stability_margin (m): core.stability.signed_margin of the centre of mass to the contact
  points of the feet (horizontal plane); no foot down: minus the distance to the nearest foot;
- energy (J): the sum over physics steps of dt * sum over muscles |torque * joint velocity|,
  taken at the start of each step (the actuator force and velocity mj_step computed);
- body_contact: 1.0 when the body itself touches the floor (it has fallen).

The state (`get_state`) is MuJoCo's full integration state (mj_getState with
mjSTATE_INTEGRATION: time, qpos, qvel, activations, warm start, controls, ...) plus the
step count, the energy, the distance walked, the last step's forward displacement and length and the centre of mass's (x, y) at its start
and end, all as JSON numbers.
"""

from __future__ import annotations

import ctypes
import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import mujoco
import numpy as np

from . import stability
from .legs import LEGS, STEP_TOLERANCE, command_values, whole_steps
from .params import as_number
from .timing import MAX_WORK_PER_STEP, too_much_work

#: Output names in the order `outputs()` gives them (the manifest's order).
OUTPUTS = (tuple(f"contact_{leg}" for leg in LEGS) + tuple(f"angle_{leg}" for leg in LEGS)
           + tuple(f"lift_{leg}" for leg in LEGS)
           + tuple(f"foot_{axis}_{leg}" for axis in "xyz" for leg in LEGS)
           + ("body_x", "body_y", "body_z", "body_position", "body_velocity", "roll", "pitch", "yaw", "stability_margin",
              "energy", "body_contact"))


def _noted_warnings() -> list[str]:
    """The list MuJoCo's warnings are noted in while it steps, issued as Python warnings after the
    step (one line each through the CLI, once per kind). MuJoCo's default handler prints them and
    appends them to MUJOCO_LOG.TXT in the working folder (a link planted there would be followed).
    The handler is one for the process: a ctypes callback (it takes the GIL, which the bindings
    release around mj_step, and raises nothing into MuJoCo's C frames), made once and kept on the
    `mujoco` module itself, so that every copy of this module (an FMU carries its own) shares it
    and none can free it while MuJoCo still points at it."""
    shared = getattr(mujoco, "_obbcpg_warnings", None)
    if shared is None:
        noted: list[str] = []
        handler = ctypes.CFUNCTYPE(None, ctypes.c_char_p)(lambda m: noted.append(m.decode("utf-8", "replace")))
        library = ctypes.CDLL(next(Path(mujoco.__file__).parent.glob("libmujoco.so*")))  # the bindings' own
        ctypes.c_void_p.in_dll(library, "mju_user_warning").value = ctypes.cast(handler, ctypes.c_void_p).value
        shared = mujoco._obbcpg_warnings = (noted, handler, library)
    return shared[0]


_NOTED = _noted_warnings()


def _issue_noted() -> None:
    """Each warning MuJoCo noted since the last call, as a RuntimeWarning of the caller's caller."""
    while _NOTED:
        warnings.warn(f"MuJoCo: {' '.join(_NOTED.pop(0).split())}", RuntimeWarning, stacklevel=3)


#: The MuJoCo state an FMU state holds (get_state; the native flavour's C names it the same).
STATE_SIGNATURE = "mjSTATE_INTEGRATION"
_STATE = getattr(mujoco.mjtState, STATE_SIGNATURE)
#: Longest physics step (s): half the contacts' 2 ms time constant (the MJCF's solref). MuJoCo's
#: docs ask for a time constant of at least two time steps and clamp it to that (refsafe), so a
#: longer step makes softer contacts than the model says, and unstable ones (docs/physics.md).
MAX_PHYSICS_STEP = 0.001
#: Friction range: MuJoCo's own least (mjMINMU, it clamps below) to the most at which the
#: pyramidal friction cone still holds the body up (measured: at 10 it sinks 5 mm into the
#: floor, at 30 half a metre, at 1e300 the state is NaN; docs/physics.md).
MIN_FRICTION, MAX_FRICTION = mujoco.mjMINMU, 5.0


def state_size(mjcf: str | Path) -> int:
    """How many numbers MuJoCo's STATE_SIGNATURE state of the MJCF's model has."""
    return mujoco.mj_stateSize(mujoco.MjModel.from_xml_path(str(mjcf)), _STATE)


def library_version() -> int:
    """mj_version() of the MuJoCo library the bindings run (3.17.0: 3017000)."""
    return mujoco.mj_version()


@dataclass(frozen=True)
class PhysicsOptions:
    """The FMU's physics parameters: MuJoCo time step (s), solver iterations and tolerance,
    and the feet's sliding friction on the floor."""

    physics_step: float = 0.0005
    solver_iterations: int = 100
    solver_tolerance: float = 1e-8
    friction: float = 0.8

    def __post_init__(self):
        step = as_number(self.physics_step, "physics_step = {value!r}: must be a number of seconds > 0")
        if not (math.isfinite(step) and step > 0):
            raise ValueError(f"physics_step = {self.physics_step!r}: must be a finite number of seconds > 0")
        if step > MAX_PHYSICS_STEP:
            raise ValueError(f"physics_step = {self.physics_step!r}: at most {MAX_PHYSICS_STEP!r} s (half the "
                             f"contacts' time constant; MuJoCo is unstable past it)")
        if isinstance(self.solver_iterations, bool) or not isinstance(self.solver_iterations, int) \
                or self.solver_iterations < 1:
            raise ValueError(f"solver_iterations = {self.solver_iterations!r}: must be an integer >= 1")
        if self.solver_iterations > MAX_WORK_PER_STEP:
            raise ValueError(f"solver_iterations = {self.solver_iterations!r}: at most {MAX_WORK_PER_STEP} "
                             f"(the work one step may do)")
        tolerance = as_number(self.solver_tolerance, "solver_tolerance = {value!r}: must be a number >= 0")
        if not (math.isfinite(tolerance) and tolerance >= 0):
            raise ValueError(f"solver_tolerance = {self.solver_tolerance!r}: must be a finite number >= 0")
        friction = as_number(self.friction, "friction = {value!r}: must be a number > 0")
        if not (math.isfinite(friction) and friction > 0):
            raise ValueError(f"friction = {self.friction!r}: must be a finite number > 0")
        if not MIN_FRICTION <= friction <= MAX_FRICTION:
            raise ValueError(f"friction = {self.friction!r}: must lie in [{MIN_FRICTION!r}, {MAX_FRICTION!r}] "
                             f"(MuJoCo is unstable outside)")


class MujocoBody:
    """The hexapod of an MJCF file, stepped by `step(t, h, commands)` (a core.body.Body); starts at
    `start_time` (s) standing on its six feet, muscles relaxed."""

    @classmethod
    def build(cls, parameters: Mapping[str, Any], files: Mapping[str, Path], start_time: float) -> MujocoBody:
        """The body of the MJCF file `files["mjcf"]` with MujocoHexapod's physics parameters, from
        `start_time` (s)."""
        options = PhysicsOptions(*(parameters[name] for name in ("physics_step", "solver_iterations",
                                                                  "solver_tolerance", "friction")))
        return cls(files["mjcf"], options, start_time)

    def __init__(self, mjcf: str | Path, options: PhysicsOptions = PhysicsOptions(), start_time: float = 0.0):
        if isinstance(start_time, bool) or not isinstance(start_time, (int, float)) or not math.isfinite(start_time):
            raise ValueError(f"start_time = {start_time!r}: must be a finite number of seconds")
        self.options = options
        self.start_time = float(start_time)  #: s
        m = self.model = mujoco.MjModel.from_xml_path(str(mjcf))
        m.opt.timestep = float(options.physics_step)
        m.opt.iterations = options.solver_iterations
        m.opt.tolerance = float(options.solver_tolerance)
        m.geom_friction[:, 0] = float(options.friction)  # every geom: a contact takes the larger of two
        self.data = mujoco.MjData(m)
        name = lambda kind, n: mujoco.mj_name2id(m, kind, n)  # noqa: E731
        body, geom, joint, actuator = (mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_JOINT,
                                       mujoco.mjtObj.mjOBJ_ACTUATOR)
        self._torso = name(body, "torso")
        self._torso_geom, self._floor = name(geom, "torso"), name(geom, "floor")
        self._feet = [name(geom, f"foot_{leg}") for leg in LEGS]
        self._yaw = [int(m.jnt_qposadr[name(joint, f"yaw_{leg}")]) for leg in LEGS]
        self._lift = [int(m.jnt_qposadr[name(joint, f"lift_{leg}")]) for leg in LEGS]
        #: ctrl index of each command in COMMANDS order: flexors drive protract and lift, extensors
        #: retract and depress
        self._ctrl = ([[name(actuator, f"protract_{leg}"), name(actuator, f"lift_{leg}")] for leg in LEGS]
                      + [[name(actuator, f"retract_{leg}"), name(actuator, f"depress_{leg}")] for leg in LEGS])
        missing = [i for i in [self._torso, self._torso_geom, self._floor, *self._feet]
                   + [j for pair in self._ctrl for j in pair] if i < 0]
        if missing or min(self._yaw + self._lift) < 0:
            raise ValueError(f"{mjcf}: not a hexapod of models/mujoco_hexapod.xml's names (torso, floor, "
                             f"foot_<leg>, yaw_<leg>, lift_<leg>, protract/retract/lift/depress_<leg>)")
        self.steps = 0  #: physics steps since start_time
        self.energy = 0.0  #: J
        self.distance = 0.0  #: m walked forward (body_position)
        self._advance = 0.0  #: m, forward displacement over the last step
        self._h = 0.0  #: s, the last communication step
        mujoco.mj_fwdPosition(m, self.data)
        self._xy = self.data.subtree_com[self._torso][:2].tolist()  #: (x, y) of the centre of mass, m

    @property
    def time(self) -> float:
        """Model time (s): start_time plus the physics steps taken times physics_step."""
        return self.start_time + self.steps * self.model.opt.timestep

    def step(self, t: float, h: float, commands: Mapping[str, float]) -> None:
        """Advance from t to t + h (s) with the commands held; refuses bad input before changing anything.
        `t` must be the model time (after a set_state, the time of that state)."""
        n = whole_steps(h, self.model.opt.timestep, "physics_step")
        iterations = self.options.solver_iterations
        if n * iterations > MAX_WORK_PER_STEP:
            raise too_much_work(f"communication step h = {h!r} s", float(n * iterations),
                                f"physics steps x solver iterations (physics_step = {self.model.opt.timestep!r} s, "
                                f"solver_iterations = {iterations})")
        at = t if type(t) is float else as_number(t, "t = {value!r}: must be a number of seconds")
        if not abs(at - self.time) <= STEP_TOLERANCE * max(abs(at), h):
            raise ValueError(f"t = {t} s: the model is at t = {self.time} s (restore a state to go back)")
        u = command_values(t, commands)
        m, d = self.model, self.data
        ctrl = d.ctrl
        for indices, value in zip(self._ctrl, u):
            ctrl[indices] = value
        dt = m.opt.timestep
        energy = self.energy
        for _ in range(n):
            mujoco.mj_step(m, d)
            # summed left to right in actuator order (a C model gets the same bits)
            energy += dt * sum(map(abs, (d.actuator_force * d.actuator_velocity).tolist()))
        mujoco.mj_fwdPosition(m, d)
        _issue_noted()
        self.energy = energy
        self.steps += n
        (x0, y0), (x1, y1) = self._xy, d.subtree_com[self._torso][:2].tolist()
        heading = self._euler()[2]
        self._advance = (x1 - x0) * math.cos(heading) + (y1 - y0) * math.sin(heading)
        self.distance += self._advance
        self._xy = [x1, y1]
        self._h = float(h)

    def _euler(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) in rad: Z-Y-X Euler angles of the body's orientation quaternion."""
        w, x, y, z = self.data.qpos[3:7].tolist()
        roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        return roll, pitch, yaw

    def _touching(self) -> tuple[list[bool], list[tuple[float, float]], bool]:
        """Per leg whether its foot touches the floor, the horizontal contact points of the feet,
        and whether the body touches it."""
        d = self.data
        feet = self._feet
        down = [False] * len(LEGS)
        points = []
        body = False
        for (g1, g2), pos in zip(d.contact.geom.tolist(), d.contact.pos.tolist()):
            other = g2 if g1 == self._floor else g1 if g2 == self._floor else None
            if other is None:
                continue
            if other in feet:
                down[feet.index(other)] = True
                points.append((pos[0], pos[1]))
            elif other == self._torso_geom:
                body = True
        return down, points, body

    def outputs(self) -> dict[str, float]:
        """The FMU outputs by name (OUTPUTS; units in the module docstring)."""
        d = self.data
        down, points, body = self._touching()
        feet = d.geom_xpos[self._feet]
        com = d.subtree_com[self._torso].tolist()
        qpos = d.qpos.tolist()
        roll, pitch, yaw = self._euler()
        centre = (com[0], com[1])
        if points:
            margin = stability.signed_margin(points, centre)
        else:
            margin = -min(math.hypot(fx - com[0], fy - com[1]) for fx, fy in feet[:, :2].tolist())
        velocity = self._advance / self._h if self.steps else 0.0
        values = ([1.0 if c else 0.0 for c in down] + [qpos[i] for i in self._yaw] + [qpos[i] for i in self._lift]
                  + feet.T.ravel().tolist() + com + [self.distance, velocity, roll, pitch, yaw, margin, self.energy,
                                                     1.0 if body else 0.0])
        return dict(zip(OUTPUTS, values))

    def get_state(self) -> dict:
        """Everything that determines the future, as plain JSON-able values."""
        m, d = self.model, self.data
        physics = np.empty(mujoco.mj_stateSize(m, _STATE))
        mujoco.mj_getState(m, d, physics, _STATE)
        return {"start_time": self.start_time, "steps": self.steps, "energy": self.energy,
                "distance": self.distance, "advance": self._advance, "body_xy": self._xy, "h": self._h,
                "physics": physics.tolist()}

    def set_state(self, state: Mapping) -> None:
        """Restore a state from get_state (of a body of the same MJCF and options)."""
        m, d = self.model, self.data
        size = mujoco.mj_stateSize(m, _STATE)
        try:
            start_time, steps, energy = float(state["start_time"]), int(state["steps"]), float(state["energy"])
            distance, advance = float(state["distance"]), float(state["advance"])
            x, y = (float(v) for v in state["body_xy"])
            h = float(state["h"])
            physics = np.array(state["physics"], dtype=float)
            if physics.shape != (size,) or not (np.abs(physics) <= mujoco.mjMAXVAL).all():
                raise ValueError(f"physics: {physics.size} numbers, {size} finite ones within {mujoco.mjMAXVAL:g} expected")
            if (type(state["steps"]) is not int or steps < 0 or not 0.0 <= energy < math.inf
                    or not all(map(math.isfinite, (start_time, distance, advance, x, y)))
                    or not 0.0 <= h < math.inf or (steps > 0 and not h > 0.0)):
                raise ValueError(f"steps {state['steps']!r}, energy {energy!r}, h {h!r}")
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"MuJoCo body state: malformed ({error})") from None
        mujoco.mj_setState(m, d, physics, _STATE)
        mujoco.mj_fwdPosition(m, d)
        self.start_time, self.steps, self.energy, self._h = start_time, steps, energy, h
        self.distance, self._advance, self._xy = distance, advance, [x, y]
