"""PythonFmu2Slave's get/set functions (value references mapped to attributes once) give what
pythonfmu 0.7.0's own give, errors included; a CPG step without an update publishes nothing new."""

import sys

import pytest
from pythonfmu import Boolean, Fmi2Slave, Integer, Real

from obbcpg.fmi.build import stage_resources
from obbcpg.fmi.catalog import declaration_of
from obbcpg.paths import FMU_SRC

sys.path.insert(0, str(FMU_SRC / "ObbCpg"))

from ObbCpg import ObbCpg as Script  # noqa: E402


@pytest.fixture(scope="module")
def resources(tmp_path_factory):
    """A resources folder as the built FMU carries it: the manifest and its data."""
    folder = tmp_path_factory.mktemp("resources")
    stage_resources(declaration_of("ObbCpg"), folder)
    return str(folder)


@pytest.fixture
def ObbCpg(resources):
    return lambda instance_name: Script(instance_name=instance_name, resources=resources)


def vrs_of(slave, kind):
    return [vr for vr, v in slave.vars.items() if isinstance(v, kind)]


@pytest.mark.parametrize("kind, ours, theirs", [(Real, "get_real", Fmi2Slave.get_real),
                                                (Integer, "get_integer", Fmi2Slave.get_integer),
                                                (Boolean, "get_boolean", Fmi2Slave.get_boolean)])
def test_get_equals_pythonfmus_own(ObbCpg, kind, ours, theirs):
    slave = ObbCpg(instance_name="obb")
    vrs = vrs_of(slave, kind)
    assert vrs
    for _ in range(2):  # the first call builds the getter, the second uses it
        for chosen in (vrs, vrs[::-1], vrs[:1], []):
            got = getattr(slave, ours)(chosen)
            assert got == theirs(slave, chosen) and [type(x) for x in got] == [type(x) for x in theirs(slave, chosen)]
        slave.do_step(0.0, 3.0)  # values change between the rounds


def test_set_equals_pythonfmus_own(ObbCpg):
    ours, theirs = ObbCpg(instance_name="a"), ObbCpg(instance_name="b")
    for kind, name, values in ((Integer, "set_integer", lambda n: list(range(2, 2 + n))),
                               (Boolean, "set_boolean", lambda n: [True] * n)):
        vrs = [vr for vr in vrs_of(ours, kind) if ours.vars[vr].causality.name == "input"]
        getattr(ours, name)(vrs, values(len(vrs)))
        getattr(Fmi2Slave, name)(theirs, vrs, values(len(vrs)))
    vrs = vrs_of(ours, Real)
    ours.set_real(vrs, [0.25] * len(vrs))
    Fmi2Slave.set_real(theirs, vrs, [0.25] * len(vrs))
    names = [v.name for v in ours.vars.values()]
    assert [getattr(ours, n) for n in names] == [getattr(theirs, n) for n in names]


@pytest.mark.parametrize("call", ["get_real", "set_real", "get_integer", "set_boolean"])
def test_a_value_reference_of_another_type_is_pythonfmus_type_error(ObbCpg, call):
    slave = ObbCpg(instance_name="obb")
    wrong = vrs_of(slave, Integer if call.endswith(("real", "boolean")) else Real)[0]
    args = ([wrong],) if call.startswith("get") else ([wrong], [1])
    with pytest.raises(TypeError) as theirs:
        getattr(Fmi2Slave, call)(slave, *args)
    with pytest.raises(TypeError) as ours:
        getattr(slave, call)(*args)
    assert str(ours.value) == str(theirs.value)


def test_a_step_without_update_keeps_the_outputs_and_one_with_an_update_publishes(ObbCpg):
    slave = ObbCpg(instance_name="obb")  # 1 s per update, Table 1 start: (0.66, 0.34)
    published = []
    slave.publish = lambda: published.append(Script.publish(slave))
    assert slave.do_step(0.0, 0.5) and published == [] and (slave.M_i, slave.M_j) == (0.66, 0.34)
    assert slave.do_step(0.5, 0.5) and len(published) == 1 and slave.M_i != 0.66  # update 1 at t = 1 s
