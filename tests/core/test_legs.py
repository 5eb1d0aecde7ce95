"""Leg dynamics (obbcpg.core.legs): step responses, limits, latch, body motion, timing, bad input."""

import json
import math

import numpy as np
import pytest

from obbcpg.core.legs import (
    LEGS,
    POSITIVE,
    LegModel,
    drive,
    load_leg_params,
    parameter_sources,
)
from obbcpg.paths import LEG_PARAMS

PARAMS = load_leg_params(LEG_PARAMS)


def commands(flexor=0.0, extensor=0.0, **per_leg):
    """All twelve commands: every flexor `flexor`, every extensor `extensor`, then overrides."""
    values = {f"flexor_{leg}": flexor for leg in LEGS} | {f"extensor_{leg}": extensor for leg in LEGS}
    values.update(per_leg)
    return values


def run(model, seconds, cmds, h=0.001):
    """Step `model` for `seconds` with constant commands; return the angle of L1 after every step."""
    angles = []
    for _ in range(round(seconds / h)):
        model.step(model.time, h, cmds)
        angles.append(model.angle[0])
    return np.array(angles)


def closed_form_step(params, command, t):
    """Angle (rad) after an extensor step `command` from rest at neutral, from the transfer function.

    phi(s) - phi_0 = -T_e u / (s (tau_a s + 1) (J s^2 + b s + k)): partial fractions over the
    three poles -1/tau_a and the roots of J s^2 + b s + k (distinct for the defaults).
    """
    poles = np.concatenate([[-1 / params.activation_time_constant],
                            np.roots([params.inertia, params.damping, params.stiffness])])
    gain = np.prod(-poles)
    response = np.ones_like(t, dtype=complex)
    for i, p in enumerate(poles):
        others = np.delete(poles, i)
        response += gain / (p * np.prod(p - others)) * np.exp(p * t)
    final = -params.retractor_torque * command / params.stiffness
    return params.neutral_angle + final * response.real


def measured_time_constant(params, command=0.5):
    """Dominant time constant (s) of an extensor step, from the log-slope of the tail."""
    angles = run(LegModel(params), 0.4, commands(extensor=command))
    final = params.neutral_angle - params.retractor_torque * command / params.stiffness
    t = 0.001 * np.arange(1, len(angles) + 1)
    tail = (t >= 0.25) & (t <= 0.4)
    slope = np.polyfit(t[tail], np.log(np.abs(angles[tail] - final)), 1)[0]
    return -1 / slope


# ---- parameters -------------------------------------------------------------------------

def test_default_parameters_are_documented_and_overdamped():
    sources = parameter_sources(LEG_PARAMS)
    assert set(sources) == set(PARAMS.as_dict())
    assert all(len(text) > 40 for text in sources.values())
    assert PARAMS.damping**2 > 4 * PARAMS.inertia * PARAMS.stiffness
    # b = 6e-7, J = 1.5e-9, k = 1.5e-5: the joint poles are -k/b * 2/(1 -+ sqrt(3)/2) ... exactly
    # tau = (b +- sqrt(b^2 - 4Jk)) / 2k = (2 +- sqrt 3) / 100 s.
    tau_a, tau_slow, tau_fast = PARAMS.time_constants()
    assert tau_a == 0.015
    assert tau_slow == pytest.approx((2 + math.sqrt(3)) / 100, rel=1e-12)
    assert tau_fast == pytest.approx((2 - math.sqrt(3)) / 100, rel=1e-12)


@pytest.mark.parametrize("name", POSITIVE)
@pytest.mark.parametrize("value", [0.0, -1e-3])
def test_non_positive_physical_parameter_is_refused_by_name(name, value):
    with pytest.raises(ValueError, match=rf"^{name} = .*must be > 0"):
        PARAMS.replace(**{name: value})


def test_bad_parameter_values_are_refused():
    with pytest.raises(ValueError, match="inertia = nan: must be finite"):
        PARAMS.replace(inertia=float("nan"))
    with pytest.raises(ValueError, match="angle_min < neutral_angle < angle_max"):
        PARAMS.replace(neutral_angle=0.7)
    with pytest.raises(ValueError, match="command_threshold = 1.0: must lie strictly between 0 and 1"):
        PARAMS.replace(command_threshold=1.0)
    with pytest.raises(ValueError, match="unknown leg parameter 'mass'"):
        PARAMS.replace(mass=1.0)


def toml_with(tmp_path, old, new):
    text = LEG_PARAMS.read_text()
    assert old in text
    path = tmp_path / "legs.toml"
    path.write_text(text.replace(old, new, 1))
    return path


def test_toml_errors_name_file_and_entry(tmp_path):
    path = toml_with(tmp_path, "value = 1.5e-9", "value = -1.5e-9")
    with pytest.raises(ValueError, match=rf"^{path}: \[parameters.inertia\] value: inertia = -1.5e-09: .*> 0"):
        load_leg_params(path)
    path = toml_with(tmp_path, 'value = 0.015\nunit = "m"', 'value = 15\nunit = "mm"')
    with pytest.raises(ValueError, match=r"\[parameters.leg_length\] unit = 'mm': must be 'm'"):
        load_leg_params(path)
    path = toml_with(tmp_path, "[parameters.damping]", "[parameters.damping_typo]")
    with pytest.raises(ValueError, match=r"\[parameters.damping_typo\]: unknown parameter"):
        load_leg_params(path)
    path = toml_with(tmp_path, 'value = 0.5\nunit = "rad"', 'value = -0.6\nunit = "rad"')
    with pytest.raises(ValueError, match=rf"^{path}: angle_min = -0.5, neutral_angle = 0.0, angle_max = -0.6"):
        load_leg_params(path)
    path = toml_with(tmp_path, "value = 0.001", "value = 0.0")
    with pytest.raises(ValueError, match=r"\[parameters.internal_step\] value: internal_step = 0.0"):
        load_leg_params(path)


# ---- step responses ---------------------------------------------------------------------

def test_extensor_step_follows_the_transfer_function():
    angles = run(LegModel(PARAMS), 0.5, commands(extensor=0.5))
    t = 0.001 * np.arange(1, len(angles) + 1)
    expected = closed_form_step(PARAMS, 0.5, t)
    assert np.max(np.abs(angles - expected)) < 1e-9
    assert angles[-1] == pytest.approx(-0.4, abs=1e-5)  # -T_e u / k = -1.2e-5 * 0.5 / 1.5e-5
    assert np.all(np.diff(angles) < 0)  # retracts monotonically: all poles real


def test_extensor_step_has_the_predicted_time_constant():
    tau_slow = PARAMS.time_constants()[1]
    assert measured_time_constant(PARAMS) == pytest.approx(tau_slow, rel=1e-4)
    # Insect scale: inertia barely matters, tau_slow is close to the passive b / k = 40 ms.
    assert tau_slow == pytest.approx(PARAMS.damping / PARAMS.stiffness, rel=0.08)


def test_time_constant_check_fails_on_a_model_with_the_wrong_damping():
    broken = PARAMS.replace(damping=2 * PARAMS.damping)
    assert measured_time_constant(broken) != pytest.approx(PARAMS.time_constants()[1], rel=0.1)
    assert measured_time_constant(broken) == pytest.approx(broken.time_constants()[1], rel=1e-4)


def test_both_commands_off_return_the_leg_to_neutral():
    for side in ("flexor", "extensor"):
        model = LegModel(PARAMS)
        pushed = run(model, 0.2, commands(**{f"{side}_L1": 1.0}))
        assert abs(pushed[-1]) == pytest.approx(0.5)  # held on a limit
        relaxed = run(model, 1.0, commands())
        assert abs(relaxed[-1] - PARAMS.neutral_angle) < 1e-9
        assert abs(relaxed[-1]) < abs(pushed[-1])
        assert np.all(np.abs(relaxed) <= 0.5)


def test_joint_limits_hold():
    for side, limit in (("extensor", PARAMS.angle_min), ("flexor", PARAMS.angle_max)):
        model = LegModel(PARAMS)
        angles = run(model, 0.5, commands(**{f"{side}_L1": 1.0}))
        assert np.all(angles >= PARAMS.angle_min) and np.all(angles <= PARAMS.angle_max)
        assert angles[-1] == limit and model.angular_velocity[0] == 0.0
        # Without the limit the same muscle would carry the leg to T / k = 0.8 rad:
        free = run(LegModel(PARAMS.replace(angle_min=-2.0, angle_max=2.0)), 0.5, commands(**{f"{side}_L1": 1.0}))
        assert abs(free[-1]) == pytest.approx(0.8, abs=1e-3)


# ---- phase latch and body -----------------------------------------------------------------

def test_phase_latches_on_the_last_rising_command():
    model = LegModel(PARAMS)
    assert model.outputs()["contact_L1"] == 1.0  # starts standing
    sequence = [  # (flexor_L1, extensor_L1) -> expected contact_L1 after the step
        ((1.0, 0.0), 0.0),  # flexor rises: swing
        ((1.0, 0.0), 0.0),  # stays on: no new edge
        ((0.0, 0.0), 0.0),  # CPG silent: keep swing
        ((0.0, 0.4), 0.0),  # graded extensor below threshold: no edge
        ((0.0, 1.0), 1.0),  # extensor rises: stance
        ((0.0, 0.0), 1.0),  # silent: keep stance
        ((1.0, 1.0), 0.0),  # both rise together: swing (as gait.latch counts co-firing)
        ((0.0, 1.0), 0.0),  # extensor stays on: no new edge
        ((0.0, 0.0), 0.0),
        ((0.0, 1.0), 1.0),
        ((1.0, 1.0), 0.0),  # flexor rises while the extensor stays on: swing
        ((0.0, 0.0), 0.0),
        ((1.0, 0.0), 0.0),
        ((1.0, 1.0), 1.0),  # extensor rises while the flexor stays on: stance
    ]
    for (f, e), contact in sequence:
        model.step(model.time, 0.01, commands(flexor_L1=f, extensor_L1=e))
        assert model.outputs()["contact_L1"] == contact, (f, e)


def test_stance_legs_push_the_body_swing_legs_do_not():
    # Every leg in stance, retracting together: the body moves at -L cos(phi) w of any leg.
    model = LegModel(PARAMS)
    run(model, 0.03, commands(extensor=1.0))
    foot = -PARAMS.leg_length * math.cos(model.angle[0]) * model.angular_velocity[0]
    assert foot > 0 and model.body_velocity == pytest.approx(foot, rel=1e-12)
    assert model.body_position == pytest.approx(-PARAMS.leg_length * math.sin(model.angle[0]), rel=1e-12)
    # Swing legs (flexor rose) move freely; the two stance legs, not moving, hold the body.
    model = LegModel(PARAMS)
    run(model, 0.1, commands(flexor=1.0, flexor_L1=0.0, flexor_R1=0.0))
    assert model.stance.tolist() == [True, False, False, True, False, False]
    assert model.angle[1] > 0.4 and model.body_velocity == 0.0 and model.body_position == 0.0
    # No foot down: no propulsion at all.
    model = LegModel(PARAMS)
    run(model, 0.1, commands(flexor=1.0))
    assert not model.stance.any() and model.body_velocity == 0.0 and model.body_position == 0.0


def test_body_position_integrates_body_velocity():
    # A fine internal step, so that the trapezoid rule resolves the 2.7 ms inertial transients.
    model = LegModel(PARAMS.replace(internal_step=1e-4))
    flexor, extensor = synthetic_gait("tripod", 20)
    trace = drive(model, flexor, extensor, 0.1)
    integral = np.concatenate([[0], np.cumsum(np.diff(trace.time) * (trace.body_velocity[1:] + trace.body_velocity[:-1]) / 2)])
    assert trace.body_position[-1] > 0.1
    assert np.max(np.abs(integral - trace.body_position)) < 1e-3 * trace.body_position[-1]


# ---- timing and state ---------------------------------------------------------------------

def test_communication_steps_of_1ms_and_10ms_give_the_same_run():
    flexor, extensor = synthetic_gait("wave", 18)
    extensor[7:9, :2] = 0.0  # a silent CPG update and a graded command for variety
    extensor[12, 3] = 0.37
    fine = drive(LegModel(PARAMS), flexor, extensor, 0.1, comm_step=0.001)
    coarse = drive(LegModel(PARAMS), flexor, extensor, 0.1, comm_step=0.01)
    every10 = slice(None, None, 10)
    assert np.array_equal(fine.time[every10], coarse.time)
    for name in ("angle", "contact", "body_velocity", "body_position"):
        assert np.max(np.abs(getattr(fine, name)[every10] - getattr(coarse, name))) <= 1e-9, name
    assert coarse.body_position[-1] > 0.01
    # The comparison is sensitive: a 10 ms internal step (joint limits met 10 ms late) differs.
    rough = drive(LegModel(PARAMS.replace(internal_step=0.01)), flexor, extensor, 0.1, comm_step=0.01)
    assert np.max(np.abs(rough.angle - coarse.angle)) > 1e-3


def test_step_must_be_a_multiple_of_the_internal_step():
    model = LegModel(PARAMS)
    for h in (0.0015, 0.0004, 0.0, -0.01, float("nan"), float("inf")):
        with pytest.raises(ValueError, match=r"communication step h = "):
            model.step(0.0, h, commands())
    model.step(0.0, 0.003 * (1 + 1e-10), commands())  # within the relative 1e-9
    assert model.steps == 3
    with pytest.raises(ValueError, match=r"t = 0.5 s: the model is at t = 0.003 s"):
        model.step(0.5, 0.001, commands())


@pytest.mark.parametrize("value, why", [
    (float("nan"), "must be finite"), (float("inf"), "must be finite"), (-float("inf"), "must be finite"),
    (-0.01, r"must lie in \[0, 1\]"), (1.5, r"must lie in \[0, 1\]"), ("high", "must be a number"),
])
def test_bad_command_is_refused_naming_input_and_time(value, why):
    model = LegModel(PARAMS)
    model.step(0.0, 0.02, commands(extensor=1.0))
    before = model.get_state()
    with pytest.raises(ValueError, match=rf"^extensor_R2 = .* at t = 0.02 s: .*{why}"):
        model.step(0.02, 0.01, commands(extensor=1.0, extensor_R2=value))
    assert model.get_state() == before  # refused whole: nothing moved


def test_missing_or_unknown_command_is_refused():
    model = LegModel(PARAMS)
    partial = commands()
    del partial["flexor_L3"]
    with pytest.raises(ValueError, match="command flexor_L3 missing at t = 0.0 s"):
        model.step(0.0, 0.001, partial)
    with pytest.raises(ValueError, match="unknown command 'flexor_L4' at t = 0.0 s"):
        model.step(0.0, 0.001, commands(flexor_L4=0.0))


def test_state_save_and_restore_reproduces_the_future():
    flexor, extensor = synthetic_gait("tetrapod", 12)
    model = LegModel(PARAMS)
    drive(model, flexor[:5], extensor[:5], 0.1)
    saved = json.loads(json.dumps(model.get_state()))  # as an FMU serializes it
    first = drive(model, flexor[5:], extensor[5:], 0.1)
    other = LegModel(PARAMS)
    other.set_state(saved)
    second = drive(other, flexor[5:], extensor[5:], 0.1)
    for name in ("time", "angle", "contact", "body_velocity", "body_position"):
        assert np.array_equal(getattr(first, name), getattr(second, name)), name
    # The latch memory is state too: with the commands remembered as already on, the
    # flexor onsets of update 5 are no rising edges, and the restored run differs.
    saved["command_on"] = [[True] * 6, [True] * 6]
    other.set_state(saved)
    third = drive(other, flexor[5:], extensor[5:], 0.1)
    assert not np.array_equal(first.contact, third.contact)
    with pytest.raises(ValueError, match="leg model state: malformed"):
        other.set_state({"steps": 3})


def test_a_restored_state_sees_the_rising_edge_of_the_commands_it_was_saved_before():
    # A step with the same commands as the last one skips the latch (no edge can be in it); a
    # restore must forget that: the model is back before the flexor rose, so the next step swings.
    model = LegModel(PARAMS)
    start = model.get_state()
    swing = commands(flexor_L1=1.0, extensor=1.0)
    model.step(model.time, 0.01, swing)
    assert model.outputs()["contact_L1"] == 0.0
    model.set_state(start)
    model.step(model.time, 0.01, swing)
    fresh = LegModel(PARAMS)
    fresh.step(fresh.time, 0.01, swing)
    assert model.outputs() == fresh.outputs() and model.outputs()["contact_L1"] == 0.0


# ---- driven by CPG-like command patterns --------------------------------------------------

#: docs/network.md, "Insect gaits": cycle length in CPG updates and swing-onset update per leg (L3 = 0),
#: one update of swing per cycle (duty factors 5/6, 2/3, 1/2).
GAITS = {
    "wave": (6, {"L3": 0, "L2": 1, "L1": 2, "R3": 3, "R2": 4, "R1": 5}),
    "tetrapod": (3, {"L3": 0, "L2": 1, "L1": 2, "R3": 1, "R2": 2, "R1": 0}),
    "tripod": (2, {"L3": 0, "L2": 1, "L1": 0, "R3": 1, "R2": 0, "R1": 1}),
}


def synthetic_gait(gait, updates):
    """Flexor/extensor outputs (updates, 6) of an ideal CPG in `gait`: flexor on for the swing update."""
    cycle, onset = GAITS[gait]
    k = np.arange(updates)[:, None]
    flexor = ((k - np.array([onset[leg] for leg in LEGS])) % cycle == 0).astype(float)
    return flexor, 1.0 - flexor


@pytest.mark.parametrize("gait, stance_legs", [("wave", 5), ("tetrapod", 4), ("tripod", 3)])
def test_synthetic_gait_walks_with_the_stroke_it_predicts(gait, stance_legs):
    cycle = GAITS[gait][0]
    period = 0.1  # s per CPG update
    flexor, extensor = synthetic_gait(gait, 10 * cycle)
    trace = drive(LegModel(PARAMS), flexor, extensor, period)
    steady = trace.time >= 4 * cycle * period
    contact = trace.contact[steady]
    assert np.all(contact[1:].sum(axis=1) == stance_legs)
    assert contact.mean() == pytest.approx((cycle - 1) / cycle, abs=0.02)
    # Each stance sweeps the foot from the front limit to the rear one (the swing reaches the
    # front limit within one update), and the body moves by the mean over the stance legs:
    # per cycle 6 legs * stroke / stance_legs, stroke = L (sin angle_max - sin angle_min).
    stroke = PARAMS.leg_length * (math.sin(PARAMS.angle_max) - math.sin(PARAMS.angle_min))
    expected = 6 * stroke / stance_legs / (cycle * period)
    assert trace.mean_velocity(4 * cycle * period) == pytest.approx(expected, rel=1e-6)


def test_synthetic_gaits_rank_wave_slowest_tripod_fastest():
    speeds = {}
    for gait, (cycle, _) in GAITS.items():
        flexor, extensor = synthetic_gait(gait, 60)
        speeds[gait] = drive(LegModel(PARAMS), flexor, extensor, 0.1, comm_step=0.01).mean_velocity(2.0)
    assert 0 < speeds["wave"] < speeds["tetrapod"] < speeds["tripod"]


def test_a_model_started_later_runs_the_same_shifted_in_time():
    flexor, extensor = synthetic_gait("tripod", 6)
    early = drive(LegModel(PARAMS), flexor, extensor, 0.1, comm_step=0.01)
    late_model = LegModel(PARAMS, start_time=2.5)
    late = drive(late_model, flexor, extensor, 0.1, comm_step=0.01)
    assert np.allclose(late.time - 2.5, early.time, rtol=0, atol=1e-12)
    assert np.array_equal(late.angle, early.angle) and np.array_equal(late.body_position, early.body_position)
    with pytest.raises(ValueError, match=r"t = 0.0 s: the model is at t = 3.1"):
        late_model.step(0.0, 0.01, commands())
    with pytest.raises(ValueError, match="start_time = nan"):
        LegModel(PARAMS, start_time=float("nan"))
