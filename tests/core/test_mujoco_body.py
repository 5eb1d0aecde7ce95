"""core.mujoco_body and models/mujoco_hexapod.xml: the body shares the leg model's data, stands,
swings a leg when its flexor fires, keeps its full state, and refuses bad input unchanged."""

import json
import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from fmuhelp import BAD_PHYSICS_OPTIONS, EDGE_PHYSICS_OPTIONS
from obbcpg.core import stability
from obbcpg.core.legs import COMMANDS, LEGS, load_leg_params
from obbcpg.core.mujoco_body import OUTPUTS, MujocoBody, PhysicsOptions
from obbcpg.fmi.catalog import declaration_of
from obbcpg.paths import LEG_PARAMS, MODELS

MJCF = MODELS / "mujoco_hexapod.xml"
PARAMS = load_leg_params(LEG_PARAMS)
STANCE = dict.fromkeys(COMMANDS[:6], 0.0) | dict.fromkeys(COMMANDS[6:], 1.0)


def run(body, seconds, commands, h=0.01):
    for _ in range(round(seconds / h)):
        body.step(body.time, h, commands)
    return body.outputs()


def test_the_mjcf_has_the_leg_models_hips_lever_joints_and_muscles():
    root = ET.parse(MJCF).getroot()
    hips = {b.get("name")[4:]: [float(x) for x in b.get("pos").split()] for b in root.iter("body")
            if b.get("name", "").startswith("leg_")}
    for leg, (x, y, z) in hips.items():
        row, side = stability.HIP_OF[leg]
        assert (x, y, z) == (getattr(PARAMS, row), side * PARAMS.hip_y, 0.0), leg
    femur = [float(v) for v in root.find(".//geom[@name='femur_L1']").get("fromto").split()]
    assert femur[4] - femur[1] == PARAMS.leg_length
    hip = root.find(".//default[@class='hip']/joint")
    assert (float(hip.get("stiffness")), float(hip.get("damping"))) == (PARAMS.stiffness, PARAMS.damping)
    yaw = root.find(".//joint[@name='yaw_R2']")
    assert [float(v) for v in yaw.get("range").split()] == [PARAMS.angle_min, PARAMS.angle_max]
    gains = {a.get("name"): float(a.get("gainprm")) for a in root.iter("general") if a.get("name")}
    assert {gains[f"protract_{leg}"] for leg in LEGS} == {PARAMS.protractor_torque}
    assert {gains[f"retract_{leg}"] for leg in LEGS} == {PARAMS.retractor_torque}
    assert float(root.find(".//default/general").get("dynprm")) == PARAMS.activation_time_constant
    body = MujocoBody(MJCF)
    assert body.model.body_subtreemass[body._torso] == pytest.approx(0.83e-3, rel=1e-12)  # Full & Tu 1991


def test_outputs_are_the_manifests_outputs_in_its_order():
    declared = [v.name for v in declaration_of("MujocoHexapod").variables if v.causality == "output"]
    assert list(OUTPUTS) == declared
    assert list(MujocoBody(MJCF).outputs()) == declared


def test_relaxed_muscles_spend_no_energy_and_the_stance_muscles_hold_the_body_on_six_feet():
    body = MujocoBody(MJCF)
    relaxed = run(body, 0.1, dict.fromkeys(COMMANDS, 0.0))
    assert relaxed["energy"] == 0.0  # no activation, no muscle torque
    out = run(body, 0.5, STANCE)
    assert [out[f"contact_{leg}"] for leg in LEGS] == [1.0] * 6 and out["body_contact"] == 0.0
    assert out["energy"] > 0
    assert 0.004 < out["body_z"] < 0.008  # hips 6 mm up when built, the body carried (m)
    assert max(abs(out["roll"]), abs(out["pitch"])) < 0.05
    # all feet retracted to the rear stop: the margin is the distance to the hull of their contacts
    points = [(out[f"foot_x_{leg}"], out[f"foot_y_{leg}"]) for leg in LEGS]
    assert out["stability_margin"] == pytest.approx(stability.signed_margin(points, (out["body_x"], out["body_y"])),
                                                    abs=1e-4)
    assert out["stability_margin"] > 0


def test_a_firing_flexor_lifts_and_protracts_its_leg_and_the_rest_keep_standing():
    body = MujocoBody(MJCF)
    run(body, 0.3, STANCE)
    swing = STANCE | {"flexor_L2": 1.0, "extensor_L2": 0.0}
    out = run(body, 0.08, swing)
    assert out["contact_L2"] == 0.0 and out["lift_L2"] > 0.1 and out["angle_L2"] > 0.3
    assert out["foot_z_L2"] > 0.002  # m above the floor (foot radius 0.5 mm)
    assert [out[f"contact_{leg}"] for leg in LEGS if leg != "L2"] == [1.0] * 5
    out = run(body, 0.1, STANCE)
    assert out["contact_L2"] == 1.0 and out["angle_L2"] < 0.0


def test_the_state_restores_the_same_future_bit_for_bit_through_json():
    body = MujocoBody(MJCF)
    tripod = STANCE | {f"flexor_{leg}": 1.0 for leg in ("L1", "R2", "L3")} | \
        {f"extensor_{leg}": 0.0 for leg in ("L1", "R2", "L3")}
    run(body, 0.2, tripod)
    saved = json.loads(json.dumps(body.get_state()))
    first = [run(body, 0.05, STANCE)]
    first.append(run(body, 0.05, tripod))
    body.set_state(saved)
    again = [run(body, 0.05, STANCE), run(body, 0.05, tripod)]
    assert again == first
    assert first[0]["contact_L1"] != first[1]["contact_L1"] or first[0]["angle_L1"] != first[1]["angle_L1"]


def test_communication_steps_of_one_and_twenty_physics_steps_give_the_same_body():
    fine, coarse = MujocoBody(MJCF), MujocoBody(MJCF)
    a = run(fine, 0.1, STANCE, h=0.0005)
    b = run(coarse, 0.1, STANCE, h=0.01)
    for name in OUTPUTS:
        if name != "body_velocity":  # the rate over the last step: its length differs
            assert a[name] == pytest.approx(b[name], abs=1e-12), name


@pytest.mark.parametrize("value, why", [(1.5, "must lie in [0, 1]"), (-1e-9, "must lie in [0, 1]"),
                                        (math.nan, "must be finite")])
def test_a_bad_command_is_refused_naming_it_and_nothing_changes(value, why):
    body = MujocoBody(MJCF)
    run(body, 0.02, STANCE)
    before = json.dumps(body.get_state())
    with pytest.raises(ValueError, match=rf"flexor_R1 = {value} at t = 0.02 s: .*{re.escape(why)}"):
        body.step(0.02, 0.01, STANCE | {"flexor_R1": value})
    assert json.dumps(body.get_state()) == before
    run(body, 0.01, STANCE | {"flexor_R1": 1.0, "extensor_R1": 0.0})  # both ends of [0, 1] are accepted


def test_a_step_that_is_not_a_whole_number_of_physics_steps_is_refused():
    body = MujocoBody(MJCF, PhysicsOptions(physics_step=0.0003))
    with pytest.raises(ValueError, match=r"h = 0.01 s: not a multiple of physics_step = 0.0003 s"):
        body.step(0.0, 0.01, STANCE)
    body.step(0.0, 0.0099, STANCE)  # 33 steps of 0.3 ms
    assert body.steps == 33
    with pytest.raises(ValueError, match=re.escape(f"t = 0.5 s: the model is at t = {33 * 0.0003} s")):
        body.step(0.5, 0.0099, STANCE)


@pytest.mark.parametrize("options, message", BAD_PHYSICS_OPTIONS)
def test_bad_physics_options_are_refused_naming_them(options, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        PhysicsOptions(**options)


@pytest.mark.parametrize("options", EDGE_PHYSICS_OPTIONS)
def test_the_limits_themselves_start_and_step(options):
    body = MujocoBody(MJCF, PhysicsOptions(**options))
    body.step(0.0, 0.001, STANCE)
    assert math.isfinite(body.outputs()["body_z"])


def test_a_step_of_more_physics_steps_x_solver_iterations_than_the_bound_is_refused_before_it_starts():
    body = MujocoBody(MJCF)  # 100 iterations: 1000 physics steps of 0.5 ms at most
    with pytest.raises(ValueError, match=re.escape(
            "communication step h = 0.5005 s needs 100100 physics steps x solver iterations (physics_step = 0.0005 s, "
            "solver_iterations = 100); at most 100000 per step")):
        body.step(0.0, 0.5005, STANCE)
    assert body.steps == 0
    fine = MujocoBody(MJCF, PhysicsOptions(physics_step=1e-7))  # was 3-5 s per 10 ms step
    with pytest.raises(ValueError, match="needs 1e[+]07 physics steps x solver iterations"):
        fine.step(0.0, 0.01, STANCE)
    body.step(0.0, 0.5, STANCE)  # 1000 x 100: the bound itself
    assert body.steps == 1000


def test_the_options_reach_mujoco_and_friction_changes_the_walk():
    slippery = MujocoBody(MJCF, PhysicsOptions(physics_step=0.00025, solver_iterations=7, solver_tolerance=1e-6,
                                               friction=0.01))
    m = slippery.model
    assert (m.opt.timestep, m.opt.iterations, m.opt.tolerance) == (0.00025, 7, 1e-6)
    assert set(m.geom_friction[:, 0].tolist()) == {0.01}
    grippy = MujocoBody(MJCF)
    tripod = [STANCE | {f"flexor_{leg}": 1.0 for leg in group} | {f"extensor_{leg}": 0.0 for leg in group}
              for group in (("L1", "R2", "L3"), ("R1", "L2", "R3"))]
    for k in range(10):
        run(slippery, 0.1, tripod[k % 2])
        run(grippy, 0.1, tripod[k % 2])
    assert grippy.outputs()["body_position"] > 0.05  # m in 1 s
    assert slippery.outputs()["body_position"] < 0.5 * grippy.outputs()["body_position"]


def test_a_malformed_state_is_refused_and_the_body_kept():
    body = MujocoBody(MJCF)
    good = body.get_state()
    for bad in ({}, good | {"physics": good["physics"][:-1]}, good | {"physics": [math.nan] * len(good["physics"])}):
        with pytest.raises(ValueError, match="MuJoCo body state: malformed"):
            body.set_state(bad)
    assert body.get_state() == good
    assert np.isfinite(list(body.outputs().values())).all()
