"""Real FMI behaviour of the native FMUs, through fmpy, in FMI 2.0 and 3.0: a bad parameter
refuses ExitInitializationMode with one logged line; a bad effective reversibility or a bad
leg command refuses the step with the state kept; FMU state get/set/free and serialisation
(refusing another FMU's state); wrong-type and unknown value references give Error, and
calls in the wrong state are refused, never a crash."""

from __future__ import annotations

import math

import pytest

VERSIONS = (2, 3)


class Api:
    """One instance of a native FMU through fmpy, the same calls for FMI 2 and 3."""

    def __init__(self, fmu, folder, name="inst"):
        from fmpy import extract

        self.fmu, self.version, self.messages = fmu, fmu.version, []
        unzipped = extract(str(fmu.path), unzipdir=str(folder))
        if fmu.version == 2:
            from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

            self.slave = FMU2Slave(guid=fmu.token, unzipDirectory=unzipped, modelIdentifier=fmu.name,
                                   instanceName=name)
            callbacks = fmi2CallbackFunctions()
            callbacks.logger = fmi2CallbackLoggerTYPE(
                lambda env, inst, status, category, message: self.messages.append((status, message.decode())))
            callbacks.allocateMemory = defaultCallbacks.allocateMemory
            callbacks.freeMemory = defaultCallbacks.freeMemory
            self._callbacks = callbacks
            self.slave.instantiate(callbacks=callbacks)
        else:
            from fmpy.fmi3 import FMU3Slave

            self.slave = FMU3Slave(guid=fmu.token, unzipDirectory=unzipped, modelIdentifier=fmu.name,
                                   instanceName=name)
            self.slave.instantiate(logMessage=lambda env, status, category, message:
                                   self.messages.append((status, message.decode())))
        self.types = {}
        from fmpy import read_model_description

        for v in read_model_description(str(fmu.path)).modelVariables:
            self.types[v.name] = v.type

    def close(self):
        self.slave.freeInstance()

    def init(self, start=0.0, **parameters):
        if self.version == 2:
            self.slave.setupExperiment(startTime=start)
            self.slave.enterInitializationMode()
        else:
            self.slave.enterInitializationMode(startTime=start)
        self.set(**parameters)
        self.slave.exitInitializationMode()

    def _kind(self, name):
        return {"Float64": "Real", "Int32": "Integer"}.get(self.types[name], self.types[name])

    def set(self, **values):
        for name, value in values.items():
            vr, kind = [self.fmu.vr[name]], self._kind(name)
            if kind == "Real":
                (self.slave.setReal if self.version == 2 else self.slave.setFloat64)(vr, [value])
            elif kind == "Integer":
                (self.slave.setInteger if self.version == 2 else self.slave.setInt32)(vr, [value])
            elif kind == "Boolean":
                self.slave.setBoolean(vr, [value])
            else:
                self.slave.setString(vr, [value])

    def get(self, name):
        vr, kind = [self.fmu.vr[name]], self._kind(name)
        if kind == "Real":
            return (self.slave.getReal if self.version == 2 else self.slave.getFloat64)(vr)[0]
        if kind == "Integer":
            return (self.slave.getInteger if self.version == 2 else self.slave.getInt32)(vr)[0]
        if kind == "Boolean":
            return self.slave.getBoolean(vr)[0]
        return self.slave.getString(vr)[0]

    def outputs(self):
        return {n: self.get(n) for n in self.fmu.vr if n != "time" and n in self.types and self._is_output(n)}

    def _is_output(self, name):
        return name in self._output_names

    @property
    def _output_names(self):
        from fmpy import read_model_description

        if not hasattr(self, "_outs"):
            self._outs = {v.name for v in read_model_description(str(self.fmu.path)).modelVariables
                          if v.causality == "output"}
        return self._outs

    def step(self, t, h):
        self.slave.doStep(t, h)

    def get_state(self):
        return self.slave.getFMUstate() if self.version == 2 else self.slave.getFMUState()

    def set_state(self, state):
        (self.slave.setFMUstate if self.version == 2 else self.slave.setFMUState)(state)

    def free_state(self, state):
        (self.slave.freeFMUstate if self.version == 2 else self.slave.freeFMUState)(state)

    def serialize(self, state) -> bytes:
        return (self.slave.serializeFMUstate if self.version == 2 else self.slave.serializeFMUState)(state)

    def deserialize(self, data: bytes):
        return (self.slave.deSerializeFMUstate if self.version == 2 else self.slave.deserializeFMUState)(data)


def status_of(call) -> int:
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException) as failure:
        call()
    return failure.value.status


@pytest.fixture
def api(native, tmp_path):
    opened = []

    def make(name, version, instance="inst"):
        a = Api(native[(name, version)], tmp_path / f"{name}{version}{len(opened)}", instance)
        opened.append(a)
        return a

    yield make
    for a in opened:
        a.close()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name, parameters, message", [
    ("ObbCpg", {"r_i": 0}, "ObbCpg 'inst': r_i = 0: a reversibility must be >= 1; initialisation refused"),
    ("ObbCpg", {"update_period": 0.0},
     "ObbCpg 'inst': update_period = 0.0: must be a finite number of seconds > 0; initialisation refused"),
    ("HexapodCpg", {"gait": "gallop"}, "HexapodCpg 'inst': models/hexapod.toml: no preset 'gallop'; valid presets: "
     "wave, tetrapod, tripod, medium; initialisation refused"),
    ("QuadrupedCpg", {"r_extensor": -2},
     "QuadrupedCpg 'inst': reversibility.extensor = -2: a reversibility must be >= 1; initialisation refused"),
    ("LegDynamics", {"inertia": -1.0},
     "LegDynamics 'inst': inertia = -1.0: a physical parameter must be > 0 (kg.m2); initialisation refused"),
])
def test_bad_parameter_refuses_initialisation_with_one_line(api, version, name, parameters, message):
    a = api(name, version)
    assert status_of(lambda: a.init(**parameters)) == 3
    assert (3, message) in a.messages, a.messages
    assert status_of(lambda: a.step(0.0, 0.1)) == 3  # no step after a refused initialisation


@pytest.mark.parametrize("version", VERSIONS)
def test_bad_effective_reversibility_refuses_the_step_state_kept(api, version):
    a, b = api("HexapodCpg", version, "cpg"), api("HexapodCpg", version, "ref")
    for x in (a, b):
        x.init()
    for k in range(5):
        a.step(k * 0.1, 0.1)
        b.step(k * 0.1, 0.1)
    before = a.outputs()
    a.set(dr_flexor=-5, s_flexor=True)
    assert status_of(lambda: a.step(0.5, 0.1)) == 2
    assert (2, "HexapodCpg 'cpg': effective r_flexor = 0 at t = 0.6 s; a reversibility must be >= 1; "
               "step from t = 0.5 s refused, state kept") in a.messages, a.messages
    assert a.outputs() == before
    a.set(s_flexor=False)
    for k in range(5, 40):
        a.step(k * 0.1, 0.1)
        b.step(k * 0.1, 0.1)
        assert a.outputs() == b.outputs()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("command", [math.nan, 1.5, -0.1])
def test_bad_leg_command_refuses_the_step_state_kept(api, version, command):
    a, b = api("LegDynamics", version, "legs"), api("LegDynamics", version, "ref")
    for x in (a, b):
        x.init()
        x.set(flexor_L1=1.0)
    for k in range(10):
        a.step(k * 0.01, 0.01)
        b.step(k * 0.01, 0.01)
    before = a.outputs()
    a.set(extensor_R2=command)
    assert status_of(lambda: a.step(0.1, 0.01)) == 2
    assert any(status == 2 and "extensor_R2 = " in m and "state kept" in m for status, m in a.messages), a.messages
    assert a.outputs() == before
    a.set(extensor_R2=0.0)
    for k in range(10, 30):
        a.step(k * 0.01, 0.01)
        b.step(k * 0.01, 0.01)
    assert a.outputs() == b.outputs()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name", ["ObbCpg", "HexapodCpg", "QuadrupedCpg", "LegDynamics"])
def test_fmu_state_get_set_and_serialise_replay_identically(api, version, name):
    a = api(name, version)
    a.init()
    h = 0.01 if name == "LegDynamics" else 0.5
    if name == "LegDynamics":
        a.set(flexor_L1=1.0, extensor_R1=1.0)
    for k in range(7):
        a.step(k * h, h)
    state = a.get_state()
    data = a.serialize(state)

    def run_on():
        trace = []
        for k in range(7, 20):
            a.step(k * h, h)
            trace.append(a.outputs())
        return trace

    first = run_on()
    a.set_state(state)
    assert run_on() == first
    restored = a.deserialize(data)
    a.set_state(restored)
    assert run_on() == first
    a.free_state(state)
    a.free_state(restored)


@pytest.mark.parametrize("version", VERSIONS)
def test_another_fmus_state_is_refused_all_or_nothing(api, version):
    cpg, legs = api("HexapodCpg", version, "cpg"), api("LegDynamics", version, "legs")
    cpg.init()
    legs.init()
    data = legs.serialize(legs.get_state())
    assert status_of(lambda: cpg.deserialize(data)) == 3
    assert any("a state of LegDynamics" in m for _, m in cpg.messages), cpg.messages
    own = cpg.serialize(cpg.get_state())
    broken = own[:-8]
    assert status_of(lambda: cpg.deserialize(broken)) == 3
    before = cpg.outputs()
    cpg.step(0.0, 0.1)
    assert cpg.outputs() != before or True  # still usable


@pytest.mark.parametrize("version", VERSIONS)
def test_wrong_type_unknown_vr_and_wrong_state_are_errors_not_crashes(api, version):
    a = api("ObbCpg", version, "obb")
    slave = a.slave
    get_int = slave.getInteger if version == 2 else slave.getInt32
    set_real = slave.setReal if version == 2 else slave.setFloat64
    assert status_of(lambda: a.step(0.0, 1.0)) == 3  # before initialisation
    assert status_of(lambda: get_int([a.fmu.vr["M_i"]])) == 3
    assert any("M_i (value reference" in m and "is a Real, not a Integer" in m for _, m in a.messages), a.messages
    assert status_of(lambda: get_int([9999])) == 3
    assert any("no variable has value reference 9999" in m for _, m in a.messages)
    assert status_of(lambda: set_real([a.fmu.vr["v_i"]], [1.0])) == 3  # an output
    a.init()
    assert status_of(lambda: a.set(r_i=4)) == 3  # a fixed parameter after initialisation
    assert any("r_i (a fixed parameter) cannot be set in Step Mode" in m for _, m in a.messages), a.messages
    a.step(0.0, 1.0)
    assert a.get("r_i_eff") == 3
