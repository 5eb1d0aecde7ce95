"""The FMI 2.0 binding of the Python flavour: a `Slave` served through pythonfmu.

It registers the declared variables with pythonfmu (units as UnitDefinitions in
modelDescription.xml), maps FMI 2 calls onto the slave (setupExperiment,
exitInitializationMode, doStep), serves get/set through lookups made once, and extends
the FMU state with the model's internal state.

No exception may leave these methods: after one, pythonfmu 0.7.0's handle_py_exception
calls cleanPyObject, which Py_DECREFs the instance, the class and the log queue
(pInstance_, pClass_, pMessages_) without setting them to NULL, and fmi2FreeInstance
releases them again -- freed memory, a crash of the host later. So errors are logged and
refused through the status doStep returns. (Only the module import at fmi2Instantiate may
fail by raising: fmi2Instantiate then returns NULL; see pythonfmu_fixes.)
A call that returns no status through pythonfmu (get, set, set state) and is refused -- a
value reference of another type, a fixed parameter set after initialisation, a state not
of this FMU -- changes nothing, logs an Error line and puts the instance in the error
state: the next doStep returns Discard.
"""

from __future__ import annotations

import json
import math
from operator import attrgetter
from typing import Any
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu import __version__ as pythonfmu_version
from pythonfmu.enums import Fmi2Status

from .declarations import NO_FEEDTHROUGH, UNITS, generation_time, generation_tool, model_version
from .slave import Slave

_TYPES = {"Real": float, "Integer": int, "Boolean": bool, "String": str}  #: the Python type of each FMI type
_KINDS = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input, "output": Fmi2Causality.output}
_VARIABILITY = {"fixed": Fmi2Variability.fixed, "discrete": Fmi2Variability.discrete,
                "continuous": Fmi2Variability.continuous}


class PythonFmu2Slave(Slave, Fmi2Slave):
    """Base of every Python-flavour FMU script: declares, then serves FMI 2.0 through pythonfmu."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.author = "obbcpg"
        self.license = "MIT"
        self.declare()
        self.description = self.declaration.description
        for v in self.declaration.variables:
            # outputs: initial = exact, so their start value is the state before the first step
            extra = {"initial": Fmi2Initial.exact} if v.causality == "output" else {}
            self.register_variable(_KINDS[v.type](
                v.name, causality=_CAUSALITY[v.causality], variability=_VARIABILITY[v.variability],
                description=v.description, start=None if v.causality == "output" else v.start, **extra))
        self.start()
        self.publish()

    def log_error(self, message: str) -> None:
        self.log(message, Fmi2Status.error)

    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:
        """pythonfmu's modelDescription plus UnitDefinitions, each Real's unit, each variable's
        min and max, the outputs' dependencies (none: NO_FEEDTHROUGH), the default experiment
        of the manifest, obbcpg's version as the model's and obbcpg as the generation tool (at
        build time only)."""
        from pythonfmu.default_experiment import DefaultExperiment

        if self.declaration.default_experiment is not None:
            self.default_experiment = DefaultExperiment(*self.declaration.default_experiment)
        root = super().to_xml(model_options)
        root.set("version", model_version())
        root.set("generationTool", generation_tool(f"Python flavour, pythonfmu {pythonfmu_version}"))
        root.set("generationDateAndTime", generation_time())
        used = self.declaration.units
        if used:
            position = [child.tag for child in root].index("CoSimulation") + 1
            definitions = Element("UnitDefinitions")
            for unit in used:
                element = SubElement(definitions, "Unit", name=unit)
                if UNITS[unit]:
                    SubElement(element, "BaseUnit", {k: str(v) for k, v in UNITS[unit].items()})
            root.insert(position, definitions)
        declared = {v.name: v for v in self.declaration.variables}
        for variable in root.find("ModelVariables"):
            v = declared[variable.get("name")]
            typed = variable.find(v.type)
            if v.unit is not None:
                typed.set("unit", v.unit)
            for key, text in v.limit_attributes().items():
                typed.set(key, text)
        for unknown in root.find("ModelStructure").iterfind("Outputs/Unknown"):
            unknown.set("dependencies", NO_FEEDTHROUGH)
        return root

    # -- FMI calls ----------------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        self.start_time = float(start_time)

    def enter_initialization_mode(self):
        self.enter_initialisation()

    def exit_initialization_mode(self):
        self.initialise()

    do_step = Slave.step  # called every communication step: no extra frame

    # -- values: pythonfmu's get/set functions with the lookups made once -------------------
    # Same results and errors as pythonfmu 0.7.0's own (a variable is an attribute of the slave
    # named like it; a value reference of another type is a TypeError), without looking up
    # each variable's class and getter closure on every call: the host calls these every step.
    def _names(self, kind) -> dict[int, str]:
        """Value reference -> attribute name of the registered variables of one pythonfmu type."""
        table = self.__dict__.setdefault("_names_by_type", {})
        if kind not in table:
            table[kind] = {vr: v.local_name for vr, v in self.vars.items() if isinstance(v, kind)}
        return table[kind]

    def _wrong_type(self, kind, vrs) -> str | None:
        names = self._names(kind)
        wrong = [vr for vr in vrs if vr not in names]
        if not wrong:
            return None
        other = self.vars.get(wrong[0])
        what = f"{other.name!r} is {type(other).__name__}" if other is not None else "no such variable"
        return f"value reference {wrong[0]} is not a {kind.__name__} ({what})"

    def _get(self, kind, convert, vrs):
        """The values of `vrs` (a list), through one attrgetter made the first time these vrs are asked for;
        zeros, refused, for a value reference not of type `kind`."""
        getters = self.__dict__.setdefault("_getters", {})
        key = (kind, *vrs)
        getter = getters.get(key)
        if getter is None:
            names = self._names(kind)
            wrong = self._wrong_type(kind, vrs)
            if wrong:
                self.refuse(f"get{kind.__name__}: {wrong}")
                return [convert(0)] * len(vrs)
            attributes = [names[vr] for vr in vrs]
            # attrgetter of one name returns the value itself, not a tuple
            getter = getters[key] = attrgetter(*attributes) if len(attributes) > 1 else \
                (lambda slave: tuple(getattr(slave, name) for name in attributes))
        return list(map(convert, getter(self)))

    def _set(self, kind, vrs, values) -> None:
        """Set all of `vrs` or, refused, none (a wrong type, or a variable fixed in the current state).
        What these vrs are is worked out the first time they are set: the host sets every step."""
        plans = self.__dict__.setdefault("_setters", {})
        key = (kind, *vrs)
        plan = plans.get(key)
        if plan is None:
            wrong = self._wrong_type(kind, vrs)
            names = None if wrong else [self._names(kind)[vr] for vr in vrs]
            fixed = None if wrong else next((n for n in names if not self._settable_when_stepping(n)), None)
            plan = plans[key] = (wrong, names, fixed)
        wrong, names, fixed = plan
        if wrong:
            return self.refuse(f"set{kind.__name__}: {wrong}")
        if fixed is not None and self.mode == "stepping":
            return self.refuse(f"set{kind.__name__}: {fixed} cannot change after initialisation "
                               f"(only inputs and tunable parameters can)")
        for name, value in zip(names, values):
            setattr(self, name, value)

    def _settable_when_stepping(self, name: str) -> bool:
        variable = self.declaration.variable(name)
        return variable.causality == "input" or variable.variability == "tunable"

    def get_real(self, vrs):
        return self._get(Real, float, vrs)

    def get_integer(self, vrs):
        return self._get(Integer, int, vrs)

    def get_boolean(self, vrs):
        return self._get(Boolean, bool, vrs)

    def set_real(self, vrs, values):
        self._set(Real, vrs, values)

    def set_integer(self, vrs, values):
        self._set(Integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._set(Boolean, vrs, values)

    # -- FMU state: the registered variables and the model's internal state ---------------
    def _get_fmu_state(self) -> dict[str, Any]:
        state = super()._get_fmu_state()
        state["__model__"] = self.model_state()
        state["__time__"] = self.time
        return state

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        """Restore a state of this FMU all or nothing; anything else is refused, nothing changed."""
        expected = {v.name for v in self.vars.values()} | {"__model__", "__time__"}
        if not isinstance(state, dict) or set(state) != expected:
            reason = state.get("__invalid__") if isinstance(state, dict) else None
            return self.refuse(f"setFMUstate: {reason or 'not a state of this ' + self.modelName + ' FMU'}")
        before = self._get_fmu_state()
        try:
            self._restore(state)
        except Exception as error:  # noqa: BLE001 -- a state that does not fit: undo what was set
            try:
                self._restore(before)
            except Exception:  # noqa: BLE001
                pass
            self.refuse(f"setFMUstate: not a state of this {self.modelName} FMU ({error})")

    def _restore(self, state: dict[str, Any]) -> None:
        state = dict(state)
        model, time = state.pop("__model__"), state.pop("__time__")
        if type(time) is not float or not math.isfinite(time) or time < self.start_time:
            raise ValueError(f"time = {time!r}")
        for v in self.declaration.variables:
            value = state[v.name]
            if type(value) is not _TYPES[v.type] or (v.type == "Integer" and not -2**31 <= value < 2**31) or \
                    (v.type == "Real" and v.causality == "output" and not math.isfinite(value)):
                raise ValueError(f"{v.name} = {value!r}")
        super()._set_fmu_state(state)
        self.time = time
        self.restore_model(model)
        self.publish()

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict[str, Any]:
        """A serialised state, or a marker that it is not one (refused by `_set_fmu_state`);
        pythonfmu calls it on the class."""
        try:
            return json.loads(bytes(state).decode("utf-8"))
        except Exception as error:  # noqa: BLE001
            return {"__invalid__": f"not a serialised FMU state ({type(error).__name__})"}
