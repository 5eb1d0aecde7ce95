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
"""

from __future__ import annotations

from operator import attrgetter
from typing import Any
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

from .declarations import UNITS
from .slave import Slave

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
        """pythonfmu's modelDescription plus UnitDefinitions and each Real's unit."""
        root = super().to_xml(model_options)
        used = self.declaration.units
        if used:
            position = [child.tag for child in root].index("CoSimulation") + 1
            definitions = Element("UnitDefinitions")
            for unit in used:
                element = SubElement(definitions, "Unit", name=unit)
                if UNITS[unit]:
                    SubElement(element, "BaseUnit", {k: str(v) for k, v in UNITS[unit].items()})
            root.insert(position, definitions)
        units = {v.name: v.unit for v in self.declaration.variables if v.unit}
        for variable in root.find("ModelVariables"):
            unit = units.get(variable.get("name"))
            if unit is not None:
                variable.find("Real").set("unit", unit)
        return root

    # -- FMI calls ----------------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        self.start_time = float(start_time)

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

    def _get(self, kind, convert, vrs):
        """The values of `vrs` (a list), through one attrgetter made the first time these vrs are asked for."""
        getters = self.__dict__.setdefault("_getters", {})
        key = (kind, *vrs)
        getter = getters.get(key)
        if getter is None:
            names = self._names(kind)
            for vr in vrs:
                if vr not in names:
                    raise TypeError(f"Variable with valueReference={vr} is not of type {kind.__name__}!")
            attributes = [names[vr] for vr in vrs]
            # attrgetter of one name returns the value itself, not a tuple
            getter = getters[key] = attrgetter(*attributes) if len(attributes) > 1 else \
                (lambda slave: tuple(getattr(slave, name) for name in attributes))
        return list(map(convert, getter(self)))

    def _set(self, kind, vrs, values) -> None:
        names = self._names(kind)
        for vr, value in zip(vrs, values):
            if vr not in names:
                raise TypeError(f"Variable with valueReference={vr} is not of type {kind.__name__}!")
            setattr(self, names[vr], value)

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
        return state

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        state = dict(state)
        model = state.pop("__model__")
        super()._set_fmu_state(state)
        self.restore_model(model)
        self.publish()
