"""LegDynamics.fmu: static checks, the FMU against the model it wraps, co-simulation with
HexapodCpg.fmu, state, bad input (docs/fmus.md)."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from fmuhelp import Instance, extracted, plants, refused_initialisation
from obbcpg.core import network
from obbcpg.core.legs import COMMANDS, LEGS, UNITS, LegModel, drive, load_leg_params
from obbcpg.analysis.walking import cpg_commands, walk
from obbcpg.paths import HEXAPOD, LEG_PARAMS

PARAMS = load_leg_params(LEG_PARAMS)
NET = network.load(HEXAPOD)
OUTPUTS = [f"angle_{leg}" for leg in LEGS] + [f"contact_{leg}" for leg in LEGS] + ["body_velocity", "body_position", "stability_margin"]


@pytest.fixture
def legs_fmu(fmus):
    with plants(fmus["LegDynamics"], OUTPUTS) as make:
        yield make


def model_outputs(model):
    out = model.outputs()
    return np.array([out[n] for n in OUTPUTS])


def test_fmpy_validate_finds_no_problems(fmus):
    done = subprocess.run([os.path.join(os.path.dirname(sys.executable), "fmpy"), "validate", str(fmus["LegDynamics"])],
                          capture_output=True, text=True)
    assert done.returncode == 0 and "No problems found" in done.stdout, done.stdout + done.stderr


def test_fmu_manipulation_toolbox_check_is_clean(fmus):
    done = subprocess.run([os.path.join(os.path.dirname(sys.executable), "fmutool"), "-input",
                           str(fmus["LegDynamics"]), "-check"], capture_output=True, text=True)
    report = done.stdout + done.stderr
    assert done.returncode == 0, report
    assert "compliant with FMI-2.0" in report and "No semantic error" in report, report
    assert "ERROR" not in report and "WARNING" not in report


def test_model_description_has_the_interface_variables_with_units(fmus):
    md = read_model_description(str(fmus["LegDynamics"]))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    by_name = {v.name: v for v in md.modelVariables}
    for name in COMMANDS:
        assert (by_name[name].causality, by_name[name].type) == ("input", "Real")
    for name in OUTPUTS:
        assert (by_name[name].causality, by_name[name].type) == ("output", "Real")
    assert by_name["angle_L1"].unit == "rad" and by_name["body_velocity"].unit == "m/s"
    assert by_name["body_position"].unit == "m"
    for name, unit in UNITS.items():
        variable = by_name[name]
        assert (variable.causality, variable.unit, float(variable.start)) == ("parameter", unit, getattr(PARAMS, name))
        assert "Default:" in variable.description  # the source of the default, from models/legs.toml


def test_fmu_follows_the_model_within_1e9_driven_by_the_tripod(legs_fmu):
    flexor, extensor = cpg_commands(NET, "tripod", 12)
    model, fmu = LegModel(PARAMS), legs_fmu()
    assert np.array_equal(fmu.outputs(), model_outputs(model))
    worst = 0.0
    for k in range(len(flexor)):
        commands = np.concatenate([flexor[k], extensor[k]])
        for _ in range(10):  # communication step 10 ms, CPG update 0.1 s
            model.step(model.time, 0.01, dict(zip(COMMANDS, commands)))
            fmu.step(0.01, commands)
            worst = max(worst, np.max(np.abs(fmu.outputs() - model_outputs(model))))
    assert worst <= 1e-9
    assert fmu.outputs()[OUTPUTS.index("body_position")] > 0.1


@pytest.mark.parametrize("gait, r_flexor", [("wave", 5), ("tetrapod", 2), ("tripod", 1)])
def test_hexapodcpg_and_legdynamics_cosimulated_walk_like_the_core(fmus, legs_fmu, gait, r_flexor):
    """A hand-made master, 10 ms steps: at each communication point the CPG's outputs (its last
    update) go to the legs, then both step. That is the timing of walking.walk."""
    period, updates = 0.1, 30
    with extracted(fmus["HexapodCpg"]) as (folder, md):
        cpg = Instance(folder, md, "cpg", {"gait": gait, "r_flexor": r_flexor})
        cpg_vr = [cpg.vars[n].valueReference for n in COMMANDS]
        legs = legs_fmu()
        for n in range(round(updates * period / 0.01)):
            commands = cpg.fmu.getReal(cpg_vr)
            legs.step(0.01, commands)
            cpg.fmu.doStep(n * 0.01, 0.01)
        final = legs.outputs()
        cpg.free()
    reference = walk(gait, period, updates, PARAMS, NET, comm_step=0.01).trace
    assert np.max(np.abs(final[:6] - reference.angle[-1])) <= 1e-9
    position, margin = final[OUTPUTS.index("body_position")], final[OUTPUTS.index("stability_margin")]
    assert position == pytest.approx(reference.body_position[-1], abs=1e-9)
    assert position > 0
    assert margin == pytest.approx(reference.stability_margin[-1], abs=1e-9)


def test_fmu_communication_steps_of_1ms_and_10ms_agree(legs_fmu):
    flexor, extensor = cpg_commands(NET, "wave", 6)
    fine, coarse = legs_fmu("fine"), legs_fmu("coarse")
    for k in range(len(flexor)):
        commands = np.concatenate([flexor[k], extensor[k]])
        for _ in range(10):
            for _ in range(10):
                fine.step(0.001, commands)
            coarse.step(0.01, commands)
            assert np.max(np.abs(fine.outputs() - coarse.outputs())) <= 1e-9


def test_fmu_state_save_and_restore_reproduces_the_future(legs_fmu):
    flexor, extensor = cpg_commands(NET, "tetrapod", 8)
    fmu = legs_fmu()
    rows = [np.concatenate([flexor[k], extensor[k]]) for k in range(len(flexor))]
    for row in rows[:3]:
        fmu.step(0.1, row)

    def future():
        record = []
        for row in rows[3:]:
            for _ in range(5):
                fmu.step(0.02, row)
                record.append(fmu.outputs())
        return np.array(record)

    first, again, third = fmu.replays(future)
    assert np.array_equal(again, first) and np.array_equal(third, first)
    assert len(np.unique(first[:, OUTPUTS.index("contact_L1")])) == 2  # phases change in the replayed span


@pytest.mark.parametrize("value, why", [(math.nan, "must be finite"), (math.inf, "must be finite"),
                                        (1.5, "must lie in [0, 1]"), (-0.2, "must lie in [0, 1]")])
def test_fmu_refuses_a_bad_command_naming_input_and_time(legs_fmu, value, why):
    error = legs_fmu().refused_command(np.ones(12), "flexor_R3", value)
    assert f"LegDynamics 'legs': flexor_R3 = {value} at t = 0.05 s: " in error and why in error


def test_fmu_refuses_a_step_that_is_not_a_multiple_of_the_internal_step(legs_fmu):
    fmu = legs_fmu()
    with pytest.raises(FMICallException):
        fmu.step(0.0025, np.zeros(12))
    assert any("not a multiple of internal_step = 0.001 s" in m for _, m in fmu.log), fmu.log


@pytest.mark.parametrize("start, message", [
    ({"damping": 0.0}, "damping = 0.0: a physical parameter must be > 0 (N.m.s/rad); initialisation refused"),
    ({"inertia": -1e-9}, "inertia = -1e-09: a physical parameter must be > 0 (kg.m2); initialisation refused"),
    ({"internal_step": 0.0}, "internal_step = 0.0: a physical parameter must be > 0 (s)"),
    ({"angle_max": -0.6}, "angle_min = -0.5, neutral_angle = 0.0, angle_max = -0.6: need angle_min < neutral_angle"),
    ({"leg_length": math.nan}, "leg_length = nan: must be finite"),
])
def test_fmu_initialisation_fails_naming_a_bad_parameter(fmus, start, message):
    """As for the CPG FMUs (docs/fmus.md): the error is logged at exitInitializationMode and
    every doStep is then refused."""
    logged_at_init, refused = refused_initialisation(fmus["LegDynamics"], start, 0.01)
    assert len(logged_at_init) == 1 and f"LegDynamics 'bad': {message}" in logged_at_init[0], logged_at_init
    assert "\n" not in logged_at_init[0]
    assert refused == [logged_at_init[0] + "; no step is possible"]


def test_fmu_with_changed_parameters_matches_the_model_with_them(legs_fmu):
    changed = {"damping": 1.2e-6, "internal_step": 0.0005, "leg_length": 0.02}
    fmu = legs_fmu(start=changed)
    flexor, extensor = cpg_commands(NET, "tripod", 4)
    model = LegModel(PARAMS.replace(**changed))
    trace = drive(model, flexor, extensor, 0.1, comm_step=0.1)
    for k in range(len(flexor)):
        fmu.step(0.1, np.concatenate([flexor[k], extensor[k]]))
    assert np.max(np.abs(fmu.outputs() - model_outputs(model))) <= 1e-9
    assert trace.body_position[-1] != pytest.approx(drive(LegModel(PARAMS), flexor, extensor, 0.1).body_position[-1])


def test_fmu_started_at_a_later_time_walks_the_same(fmus):
    """simulate_fmu with start_time = 2 s and a constant retractor command on every leg."""
    from fmpy import simulate_fmu

    signals = np.array([(2.0,) + (0.0,) * 6 + (1.0,) * 6], dtype=[("time", float)] + [(n, float) for n in COMMANDS])
    result = simulate_fmu(str(fmus["LegDynamics"]), start_time=2.0, stop_time=2.3, output_interval=0.01,
                          input=signals, output=["angle_L1", "body_position"])
    model = LegModel(PARAMS)
    for _ in range(30):
        model.step(model.time, 0.01, dict.fromkeys(COMMANDS[:6], 0.0) | dict.fromkeys(COMMANDS[6:], 1.0))
    assert result["time"][-1] == pytest.approx(2.3)
    assert result["angle_L1"][-1] == pytest.approx(model.angle[0], abs=1e-9) == PARAMS.angle_min
    assert result["body_position"][-1] == pytest.approx(model.body_position, abs=1e-9)
    assert model.body_position == pytest.approx(-PARAMS.leg_length * math.sin(PARAMS.angle_min))
