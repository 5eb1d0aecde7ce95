"""fmi.kinds: every kind of FMU declared once, its entry true to the shipped manifests, every
key it names resolved by the layer that owns it; and core.body, what a body the CPG drives is."""

import importlib.util
import inspect
import shutil
from dataclasses import replace
from types import SimpleNamespace

import pytest

from obbcpg.analysis import physics, replay
from obbcpg.conformance import reference
from obbcpg.core import legs as leg_model
from obbcpg.core.body import Body
from obbcpg.core.mujoco_body import MujocoBody
from obbcpg.core.network import load as load_network
from obbcpg.fmi import kinds
from obbcpg.fmi.catalog import discover
from obbcpg.fmi.declarations import load_declaration
from obbcpg.fmi.native import build, codegen
from obbcpg.fmi.plant import PlantSlave
from obbcpg.paths import DATA, FMU_SRC, LEG_PARAMS

DECLARATIONS = discover()


def _shipped(kind: str):
    """The first shipped FMU of that kind."""
    return next(d for d in DECLARATIONS.values() if d.kind == kind)


def test_every_kind_is_shipped_and_every_shipped_fmu_is_of_a_kind():
    assert {d.kind for d in DECLARATIONS.values()} == set(kinds.REGISTRY)


@pytest.mark.parametrize("name", sorted(DECLARATIONS))
def test_each_kind_agrees_with_the_manifests_of_its_fmus(name):
    d = DECLARATIONS[name]
    kind = kinds.kind_named(d.kind)
    given = {key for key in kinds.KEYS if getattr(d, key) is not None}
    assert set(kind.required) <= given <= set(kind.keys)
    if kind.legs == kinds.NETWORK:
        assert d.legs == load_network(DATA / d.network).legs
    else:
        assert d.legs == (leg_model.LEGS if kind.legs == kinds.LEG_MODEL else None)
    inputs = tuple(v.name for v in d.variables if v.causality == "input")
    assert d.commands == (inputs if kind.role == kinds.BODY else ())
    assert kind.physical == any(check == "contact" for check in d.checks.values())  # the ground decides its contacts
    assert all((build.C_MODELS / source).is_file() for source in kind.c_sources)
    assert (codegen.cpg_size(d, DATA) is not None) == (kind.role == kinds.CPG)
    spec = importlib.util.spec_from_file_location(f"_kinds_{name}", FMU_SRC / name / f"{name}.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert issubclass(getattr(script, name), kind.slave_class())
    if kind.body:
        assert "start" not in vars(getattr(script, name))  # a body's FMU builds what its kind names


def test_the_leg_model_kind_has_the_leg_models_commands():
    assert _shipped("legs").commands == leg_model.COMMANDS == _shipped("mujoco").commands


def test_an_unknown_kind_is_refused_in_one_line_naming_it_and_the_known_kinds(tmp_path):
    known = "obb, network_cpg, legs, mujoco, signal_table"
    with pytest.raises(ValueError) as error:
        kinds.kind_named("wheel")
    assert str(error.value) == f"kind = 'wheel': must be one of {known}"
    (tmp_path / "fmu.toml").write_text('model_name = "Wheel"\nkind = "wheel"\n')
    with pytest.raises(ValueError) as error:
        load_declaration(tmp_path)
    assert str(error.value) == f"{tmp_path / 'fmu.toml'}: kind = 'wheel': must be one of {known}"


@pytest.mark.parametrize("model, edit, message", [
    ("MujocoHexapod", lambda t: t.replace('mjcf = "models/mujoco_hexapod.xml"\n', ""),
     "a MuJoCo body needs mjcf = <its MJCF file>"),
    ("HexapodCpg", lambda t: t.replace('network = "models/hexapod.toml"\n', ""),
     "a network CPG needs network = <its network file>"),
    ("LegDynamics", lambda t: t.replace("[default_experiment]", 'network = "models/hexapod.toml"\n[default_experiment]'),
     "network: kind 'legs' has none (only kind network_cpg)"),
    ("ObbCpg", lambda t: t + "\n[table]\ntime = [0.0]\n", "table: kind 'obb' has none (only kind signal_table)"),
])
def test_a_manifest_lacking_a_key_its_kind_needs_or_giving_one_it_has_none_of_is_one_line(tmp_path, model, edit,
                                                                                        message):
    folder = tmp_path / model
    shutil.copytree(FMU_SRC / model, folder)
    (folder / "fmu.toml").write_text(edit((folder / "fmu.toml").read_text()))
    with pytest.raises(ValueError) as error:
        load_declaration(folder, DATA)
    assert str(error.value) == f"{folder / 'fmu.toml'}: {message}"


@pytest.mark.parametrize("kind", sorted(kinds.REGISTRY))
def test_every_key_a_kind_names_has_its_entry_in_the_layer_that_owns_it(kind):
    entry = kinds.REGISTRY[kind]
    assert entry.reference in reference.GENERATORS
    assert entry.data_section is None or entry.data_section in codegen.DATA_SECTIONS
    assert set(entry.libraries) <= set(build.LIBRARIES)


def test_a_kind_whose_key_has_no_entry_is_named(monkeypatch):
    legs = _shipped("legs")
    monkeypatch.setitem(kinds.REGISTRY, "legs", replace(kinds.REGISTRY["legs"], reference="legs_v2",
                                                        data_section="legs_v2", libraries=("bullet",)))
    with pytest.raises(ValueError) as error:
        reference.generator(legs)
    assert str(error.value) == ("kind 'legs': 'legs_v2' is not one of conformance.reference.GENERATORS (obb, "
                                "network_cpg, body, signal_table)")
    with pytest.raises(ValueError, match=r"^kind 'legs': 'legs_v2' is not one of fmi.native.codegen.DATA_SECTIONS"):
        codegen.data_header(legs, DATA)
    with pytest.raises(ValueError, match=r"^kind 'legs': 'bullet' is not one of fmi.native.build.LIBRARIES \(mujoco\)$"):
        build.engines(legs)


def _run(*model_names):
    """A stand-in result whose scenario has one instance per model, named like it."""
    instances = {m: SimpleNamespace(name=m, model_name=m) for m in model_names}
    return SimpleNamespace(scenario=SimpleNamespace(instances=instances, path="test.toml"))


def test_analysis_tells_a_body_and_a_physical_body_by_the_registry_alone(monkeypatch):
    for body in ("LegDynamics", "MujocoHexapod"):
        assert replay._instances(_run("HexapodCpg", body).scenario) == ("HexapodCpg", body)
    assert physics.plant_of(_run("HexapodCpg", "LegDynamics")) is None
    assert physics.plant_of(_run("HexapodCpg", "MujocoHexapod")) == "MujocoHexapod"
    monkeypatch.setitem(kinds.REGISTRY, "legs", replace(kinds.REGISTRY["legs"], physical=True))
    assert physics.plant_of(_run("HexapodCpg", "LegDynamics")) == "LegDynamics"
    monkeypatch.setitem(kinds.REGISTRY, "legs", replace(kinds.REGISTRY["legs"], role=kinds.SOURCE))
    with pytest.raises(ValueError, match="an animation needs a network CPG and a body"):
        replay._instances(_run("HexapodCpg", "LegDynamics").scenario)


def test_the_leg_model_and_the_mujoco_body_are_bodies():
    bodies = [leg_model.LegModel(leg_model.load_leg_params(LEG_PARAMS)), MujocoBody(DATA / "models" / "mujoco_hexapod.xml")]
    for body in bodies:
        assert isinstance(body, Body)
        for name in ("step", "outputs", "get_state", "set_state"):  # the protocol's parameters, by name
            assert list(inspect.signature(getattr(body, name)).parameters) == \
                list(inspect.signature(getattr(Body, name)).parameters)[1:]
        assert isinstance(body.time, float)
    assert not isinstance(SimpleNamespace(time=0.0, step=None, outputs=None, get_state=None), Body)  # no set_state


@pytest.mark.parametrize("kind", ["legs", "mujoco"])
def test_a_body_kind_names_the_body_its_fmu_and_the_reference_path_both_build(kind):
    d = _shipped(kind)
    cls = d.kind_entry.body_class()
    assert cls is {"legs": leg_model.LegModel, "mujoco": MujocoBody}[kind]
    parameters = {v.name: v.start for v in d.variables if v.causality == "parameter"}
    body = cls.build(parameters, d.files(lambda name: DATA / name), 1.5)
    assert isinstance(body, Body) and body.time == 1.5
    built = PlantSlave()  # the FMU side: the same class from the same values
    built.declaration, built.start_time, built.data_file = d, 1.5, lambda name: DATA / name
    vars(built).update(parameters)
    built.start()
    assert type(built.model) is cls and built.model.get_state() == body.get_state()
    if kind == "legs":
        assert body.params == leg_model.load_leg_params(LEG_PARAMS)  # the manifest's starts are legs.toml's values


def test_a_plant_steps_its_body_with_the_commands_of_its_declarations_legs():
    class Recorder:
        def step(self, t, h, commands):
            self.commands = commands

    plant = PlantSlave()
    plant.declaration = replace(_shipped("legs"), legs=("A", "B"))
    plant.model, plant.internal_step = Recorder(), 0.01
    plant.flexor_A, plant.flexor_B, plant.extensor_A, plant.extensor_B = 0.1, 0.2, 0.3, 0.4
    plant.advance(0.0, 0.01)
    assert plant.model.commands == {"flexor_A": 0.1, "flexor_B": 0.2, "extensor_A": 0.3, "extensor_B": 0.4}
