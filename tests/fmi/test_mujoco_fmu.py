"""MujocoHexapod.fmu (Python flavour): valid, carries its MJCF, follows core.mujoco_body bit for bit,
keeps and serialises MuJoCo's full state, and refuses bad input as the other FMUs do (docs/fmus.md)."""

import json
import math
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from fmuhelp import plants, refused_initialisation
from obbcpg.core.legs import COMMANDS
from obbcpg.core.mujoco_body import OUTPUTS, MujocoBody, PhysicsOptions
from obbcpg.paths import MODELS

MJCF = MODELS / "mujoco_hexapod.xml"
TRIPOD = [np.array([1, 0, 1, 0, 1, 0, 0, 1, 0, 1, 0, 1], dtype=float),  # flexors L1 L2 L3 R1 R2 R3, extensors
          np.array([0, 1, 0, 1, 0, 1, 1, 0, 1, 0, 1, 0], dtype=float)]


@pytest.fixture
def body_fmu(fmus):
    with plants(fmus["MujocoHexapod"], OUTPUTS) as make:
        yield make


def test_fmpy_validate_finds_no_problems_and_the_fmu_carries_its_mjcf(fmus):
    done = subprocess.run([os.path.join(os.path.dirname(sys.executable), "fmpy"), "validate",
                           str(fmus["MujocoHexapod"])], capture_output=True, text=True)
    assert done.returncode == 0 and "No problems found" in done.stdout, done.stdout + done.stderr
    with zipfile.ZipFile(fmus["MujocoHexapod"]) as archive:
        assert archive.read("resources/data/models/mujoco_hexapod.xml") == MJCF.read_bytes()
    md = read_model_description(str(fmus["MujocoHexapod"]))
    units = {v.name: v.unit for v in md.modelVariables}
    assert (units["energy"], units["physics_step"], units["body_velocity"], units["lift_R3"]) == ("J", "s", "m/s", "rad")
    assert [v.name for v in md.modelVariables if v.causality == "input"] == list(COMMANDS)


def test_the_fmu_follows_the_core_bit_for_bit_through_a_tripod(body_fmu):
    fmu = body_fmu()
    model = MujocoBody(MJCF)
    for k in range(6):
        commands = TRIPOD[k % 2]
        for _ in range(5):
            fmu.step(0.02, commands)
            model.step(model.time, 0.02, dict(zip(COMMANDS, commands.tolist())))
    assert fmu.outputs().tolist() == list(model.outputs().values())
    assert model.outputs()["body_position"] > 0.02  # m: it walked


def test_parameters_reach_the_physics(body_fmu):
    changed = {"physics_step": 0.001, "solver_iterations": 20, "friction": 0.3}
    fmu = body_fmu(start=changed)
    model = MujocoBody(MJCF, PhysicsOptions(0.001, 20, 1e-8, 0.3))
    for k in range(4):
        fmu.step(0.1, TRIPOD[k % 2])
        model.step(model.time, 0.1, dict(zip(COMMANDS, TRIPOD[k % 2].tolist())))
    assert fmu.outputs().tolist() == list(model.outputs().values())


def test_state_get_set_and_serialise_reproduce_the_future(body_fmu):
    fmu = body_fmu()
    for k in range(3):
        fmu.step(0.05, TRIPOD[k % 2])

    def future():
        out = []
        for k in range(4):
            fmu.step(0.05, TRIPOD[(k + 1) % 2])
            out.append(fmu.outputs())
        return np.array(out)

    first, again, third = fmu.replays(future)
    assert np.array_equal(again, first) and np.array_equal(third, first)
    assert len(np.unique(first[:, OUTPUTS.index("contact_L1")])) == 2  # contacts change in the replayed span


@pytest.mark.parametrize("value, why", [(math.nan, "must be finite"), (1.5, "must lie in [0, 1]"),
                                        (-0.2, "must lie in [0, 1]")])
def test_a_bad_command_is_refused_naming_input_value_and_time(body_fmu, value, why):
    error = body_fmu().refused_command(TRIPOD[1], "extensor_L3", value)
    assert f"MujocoHexapod 'legs': extensor_L3 = {value} at t = 0.05 s: " in error and why in error


def test_a_step_that_is_not_a_whole_number_of_physics_steps_is_refused(body_fmu):
    fmu = body_fmu()
    with pytest.raises(FMICallException):
        fmu.step(0.00075, TRIPOD[0])
    assert any("communication step h = 0.00075 s: not a multiple of physics_step = 0.0005 s" in m
               for _, m in fmu.log), fmu.log
    fmu.t = 0.0
    fmu.step(0.0005, TRIPOD[0])  # one physics step is a step


def test_a_step_of_more_than_100000_physics_steps_is_refused_before_any(body_fmu):
    fmu = body_fmu()
    with pytest.raises(FMICallException):
        fmu.step(50.0005, TRIPOD[0])
    assert any("communication step h = 50.0005 s needs 100001 physics steps of physics_step = 0.0005 s; "
               "at most 100000 per step" in m for _, m in fmu.log), fmu.log
    fmu.t = 0.0
    fmu.step(0.0005, TRIPOD[0])  # state kept: the instance goes on from t = 0


@pytest.mark.parametrize("start, message", [
    ({"physics_step": -0.001}, "physics_step = -0.001: must be a finite number of seconds > 0"),
    ({"solver_iterations": 0}, "solver_iterations = 0: must be an integer >= 1"),
    ({"friction": math.nan}, "friction = nan: must be a finite number > 0"),
])
def test_a_bad_parameter_fails_initialisation_naming_it(fmus, start, message):
    logged_at_init, refused = refused_initialisation(fmus["MujocoHexapod"], start, 0.01)
    assert len(logged_at_init) == 1 and f"MujocoHexapod 'bad': {message}" in logged_at_init[0], logged_at_init
    assert refused == [logged_at_init[0] + "; no step is possible"]


def test_do_step_before_initialisation_and_a_state_of_another_fmu_are_refused(fmus, body_fmu):
    fmu = body_fmu()
    fmu.step(0.01, TRIPOD[0])
    outputs = fmu.outputs()
    for serialised in (b"\x00not json", json.dumps({"energy": 1}).encode()):
        fmu.fmu.setFMUstate(fmu.fmu.deSerializeFMUstate(serialised))
        assert np.array_equal(fmu.outputs(), outputs)
    errors = [m for s, m in fmu.log if s == 3]
    assert len(errors) == 2 and all(m.startswith("MujocoHexapod 'legs': setFMUstate: ") for m in errors)
    md = fmu.inst.md
    raw = FMU2Slave(guid=md.guid, unzipDirectory=fmu.fmu.unzipDirectory, modelIdentifier="MujocoHexapod",
                    instanceName="raw")
    raw.instantiate(loggingOn=True, callbacks=fmu.inst._callbacks)
    raw.setupExperiment(startTime=0.0)
    with pytest.raises(Exception, match="fmi2DoStep failed with status 2"):
        raw.doStep(0.0, 0.01)
    assert any(m.startswith("MujocoHexapod 'raw': doStep in the instantiated state") for s, m in fmu.log if s == 3)
    raw.freeInstance()
