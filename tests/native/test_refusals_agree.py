"""The hostile sequences of the native harness (test_hostile_native.py) that an FMI 2 importer
can make of the Python flavour too, through fmpy, beside the native FMI 2 build: each refused
call gives the same status class and the same one-line message in both flavours (docs/internals.md,
"Refused calls in both flavours"), and after a refused initialisation the same outputs."""

from __future__ import annotations

import pytest

from fmuhelp import extracted

INT32_MAX = 2**31 - 1
H = 0.01


def drive(fmu, start: dict, steps: list[tuple[float, float]], outputs=()) -> tuple[list, dict]:
    """Instantiate, set `start`, initialise, then doStep each (t, h): [(call, status, first error line
    without the instance prefix)] and the `outputs` at the end."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, defaultCallbacks

    with extracted(fmu) as (folder, md):
        log = []
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(
            lambda env, inst, status, cat, message: log.append(message.decode()) if status >= 2 else None)
        callbacks.allocateMemory, callbacks.freeMemory = defaultCallbacks.allocateMemory, defaultCallbacks.freeMemory
        variables = {v.name: v for v in md.modelVariables}
        slave = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName="inst")
        slave.instantiate(callbacks=callbacks, loggingOn=True)
        results = []

        def call(name, function, *args):
            seen = len(log)
            try:
                function(*args)
                status = 0
            except FMICallException as error:
                status = error.status
            message = log[seen].split(": ", 1)[1] if len(log) > seen else None
            results.append((name, status, message))

        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        for name, value in start.items():
            v = variables[name]
            {"Real": slave.setReal, "Integer": slave.setInteger, "Boolean": slave.setBoolean,
             "String": slave.setString}[v.type]([v.valueReference], [value])
        call("exitInitializationMode", slave.exitInitializationMode)
        for t, h in steps:
            call(f"doStep({t!r}, {h!r})", slave.doStep, t, h)
        shown = {name: (slave.getInteger if variables[name].type == "Integer" else slave.getReal)(
            [variables[name].valueReference])[0] for name in outputs}
        slave.freeInstance()
        return results, shown


#: (FMU, start values, steps): a refused doStep (Discard, state kept) in both flavours.
STEP_REFUSALS = {
    "t = nan": ("ObbCpg", {}, [(float("nan"), H)]),
    "t = inf": ("LegDynamics", {}, [(float("inf"), H)]),
    "t = 1e300": ("ObbCpg", {}, [(1e300, H)]),
    "t not the instance's time": ("LegDynamics", {}, [(0.0, H), (0.5, H)]),
    "t behind the instance's time": ("HexapodCpg", {}, [(0.0, H), (0.0, H)]),
    "h = 0": ("ObbCpg", {}, [(0.0, 0.0)]),
    "h < 0": ("LegDynamics", {}, [(0.0, -H)]),
    "h = nan": ("HexapodCpg", {}, [(0.0, float("nan"))]),
    "h = 1e300": ("ObbCpg", {}, [(0.0, 1e300)]),
    "too many updates": ("HexapodCpg", {"update_period": 1e-9}, [(0.0, H)]),
    "too many internal steps": ("LegDynamics", {"internal_step": 1e-300}, [(0.0, 1e-300 * 200000)]),
    "internal_step = 1e-300, the scenario's step": ("LegDynamics", {"internal_step": 1e-300}, [(0.0, H)]),
    "effective r above the Integer range": ("ObbCpg", {"r_i": 3, "dr_i": INT32_MAX, "s_i": True}, [(0.0, 1.0)]),
    "effective r_flexor above the Integer range": ("QuadrupedCpg", {"dr_flexor": INT32_MAX, "s_flexor": True},
                                                   [(0.0, 1.0)]),
}

#: (FMU, start values): a refused initialisation in both flavours, and its message.
INIT_REFUSALS = {
    "protractor_torque = 1e308": ("LegDynamics", {"protractor_torque": 1e308}),
    "inertia = 5e-324": ("LegDynamics", {"inertia": 5e-324}),
    "damping = 1e308": ("LegDynamics", {"damping": 1e308}),
    "stiffness = 1e308": ("LegDynamics", {"stiffness": 1e308}),
    "activation_time_constant = 5e-324": ("LegDynamics", {"activation_time_constant": 5e-324}),
    "leg_length = 1e200": ("LegDynamics", {"leg_length": 1e200}),
    "r_i = 0": ("ObbCpg", {"r_i": 0}),
}


@pytest.mark.parametrize("case", sorted(STEP_REFUSALS))
def test_a_refused_step_is_the_same_discard_with_the_same_line_in_both_flavours(fmus, native, case):
    name, start, steps = STEP_REFUSALS[case]
    python, _ = drive(fmus[name], start, steps)
    compiled, _ = drive(native[(name, 2)].path, start, steps)
    assert python == compiled
    assert python[0] == ("exitInitializationMode", 0, None)
    *accepted, (_, status, message) = python[1:]
    assert all(s == 0 for _, s, _ in accepted) and status == 2  # Discard
    assert message.endswith("refused, state kept")


@pytest.mark.parametrize("case", sorted(INIT_REFUSALS))
def test_a_refused_initialisation_has_the_same_line_in_both_flavours(fmus, native, case):
    """The Python flavour cannot return Error from exitInitializationMode (pythonfmu, docs/internals.md):
    it refuses through the next doStep; the line is the same."""
    name, start = INIT_REFUSALS[case]
    python, _ = drive(fmus[name], start, [(0.0, H)])
    compiled, _ = drive(native[(name, 2)].path, start, [(0.0, H)])
    ((_, python_init, python_line), (_, python_step, python_again)) = python
    ((_, native_init, native_line), (_, native_step, _)) = compiled
    assert (python_init, python_step) == (0, 2) and (native_init, native_step) == (3, 3)
    assert python_line == native_line and python_line.endswith("; initialisation refused")
    assert python_again == f"{python_line}; no step is possible"
    assert case.split()[0] in python_line  # names the parameter


def test_the_outputs_after_a_refused_initialisation_agree(fmus, native):
    start = {"r_i": 0, "r_j": 7, "dr_j": 5, "s_j": True}
    outputs = ("r_i_eff", "r_j_eff", "v_i", "M_i")
    _, python = drive(fmus["ObbCpg"], start, [], outputs)
    _, compiled = drive(native[("ObbCpg", 2)].path, start, [], outputs)
    assert python == compiled == {"r_i_eff": 0, "r_j_eff": 12, "v_i": 1.0, "M_i": 0.66}


def test_an_effective_r_that_is_no_integer_is_not_shown_either(fmus, native):
    start = {"r_i": 0, "r_j": INT32_MAX, "dr_j": INT32_MAX, "s_j": True}
    _, python = drive(fmus["ObbCpg"], start, [], ("r_i_eff", "r_j_eff"))
    _, compiled = drive(native[("ObbCpg", 2)].path, start, [], ("r_i_eff", "r_j_eff"))
    assert python == compiled == {"r_i_eff": 0, "r_j_eff": 12}  # r_j_eff keeps its start value (r_j = 12)


#: (FMU, a change to the JSON of a Python-flavour state after 12 steps): each refused by setFMUstate.
PYTHON_STATE_DAMAGE = {
    "update counter": ("ObbCpg", lambda s: s["__model__"].update(k=s["__model__"]["k"] + 1)),
    "negative update counter": ("HexapodCpg", lambda s: s["__model__"].update(k=-1)),
    "reversibility 0": ("ObbCpg", lambda s: s["__model__"].update(r=[0, 12])),
    "reversibility above the Integer range": ("ObbCpg", lambda s: s["__model__"].update(r=[2**31, 12])),
    "reversibilities not one per group": ("HexapodCpg", lambda s: s["__model__"]["r"].__setitem__(0, 7)),
    "an output that is not the potentials'": ("ObbCpg", lambda s: s["__model__"]["v"].reverse()),
    "a potential that is not finite": ("ObbCpg", lambda s: s["__model__"]["M"][0].__setitem__(0, float("inf"))),
    "time": ("ObbCpg", lambda s: s.update(__time__="0.12")),
    "an Integer as a string": ("ObbCpg", lambda s: s.update(dr_i="1")),
    "an output that is not finite": ("LegDynamics", lambda s: s.update(body_velocity=float("nan"))),
    "an angle beyond angle_max": ("LegDynamics", lambda s: s["__model__"]["angle"].__setitem__(0, 3.0)),
    "a step count behind the time": ("LegDynamics", lambda s: s["__model__"].update(steps=3)),
    "a stance flag that is no boolean": ("LegDynamics", lambda s: s["__model__"]["stance"].__setitem__(0, 2)),
}


@pytest.mark.parametrize("case", sorted(PYTHON_STATE_DAMAGE))
def test_a_python_state_out_of_range_is_refused_and_nothing_changes(fmus, case):
    import json

    from fmuhelp import Instance

    name, damage = PYTHON_STATE_DAMAGE[case]
    with extracted(fmus[name]) as (folder, md):
        inst = Instance(folder, md, "inst")
        for k in range(12):
            inst.fmu.doStep(k * H, H)
        state = json.loads(inst.fmu.serializeFMUstate(inst.fmu.getFMUstate()))
        outputs = {v.name: inst.get(v.name) for v in md.modelVariables if v.causality == "output"}
        damage(state)
        inst.fmu.setFMUstate(inst.fmu.deSerializeFMUstate(json.dumps(state).encode()))
        assert {v.name: inst.get(v.name) for v in md.modelVariables if v.causality == "output"} == outputs
        errors = [m for s, m in inst.log if s == 3]
        assert len(errors) == 1 and f"{name} 'inst': setFMUstate: not a state of this {name} FMU" in errors[0]
        inst.free()


def _past(v, bound: str):
    """The value one past a declared limit: the next double (a Real) or whole number (an Integer)."""
    import math

    limit = getattr(v, bound)
    if v.type == "Integer":
        return limit - 1 if bound == "min" else limit + 1
    return math.nextafter(limit, -math.inf if bound == "min" else math.inf)


def _limits():
    """(FMU, variable, min or max) of every declared limit of fmu_src/."""
    from obbcpg.fmi.catalog import discover

    return [(name, v.name, bound) for name, d in discover().items() for v in d.variables
            for bound in ("min", "max") if getattr(v, bound) is not None]


def _refusals(results) -> list[str]:
    """The refusal lines of `drive`'s results."""
    return [line or "" for _, status, line in results if status]


#: Declared limits at which initialisation is refused by a rule of a combination, not the
#: limit's own: what the refusal says.
COMBINATIONS = {
    ("LegDynamics", "inertia", "min"): "protractor_torque / inertia * internal_step = inf",
    ("LegDynamics", "activation_time_constant", "min"): "1 / activation_time_constant * internal_step = inf",
    ("LegDynamics", "hip_x_front", "min"): "hip_x_hind < hip_x_middle < hip_x_front",
    ("LegDynamics", "hip_x_middle", "min"): "hip_x_hind < hip_x_middle < hip_x_front",
    ("LegDynamics", "hip_x_middle", "max"): "hip_x_hind < hip_x_middle < hip_x_front",
    ("LegDynamics", "hip_x_hind", "max"): "hip_x_hind < hip_x_middle < hip_x_front",
}


@pytest.mark.parametrize("name,variable,bound", _limits(), ids=lambda x: str(x))
def test_a_declared_limit_is_the_model_s_own_boundary_in_both_flavours(fmus, native, name, variable, bound):
    """At its min or max a parameter is accepted at initialisation (but where a rule of a
    combination refuses it: COMBINATIONS; a step may still need too many updates of a period
    of 5e-324 s) and an input at a step; one past it is refused, in both flavours."""
    from obbcpg.fmi.catalog import discover

    d = discover()[name]
    v = d.variable(variable)
    step = d.default_experiment[2]
    flavours = {"python": fmus[name]} | ({"native": native[(name, 2)].path} if (name, 2) in native else {})
    for flavour, fmu in flavours.items():
        at = _refusals(drive(fmu, {variable: getattr(v, bound)}, [(0.0, step)])[0])
        refused_at = [line for line in at if "initialisation refused" in line or v.causality == "input"]
        if (name, variable, bound) in COMBINATIONS:
            assert refused_at and COMBINATIONS[name, variable, bound] in refused_at[0], (flavour, at)
        else:
            assert not refused_at, (flavour, at)
        past = _refusals(drive(fmu, {variable: _past(v, bound)}, [(0.0, step)])[0])
        assert past and variable.split("_")[-1] in past[0], (flavour, "one past the limit", past)
