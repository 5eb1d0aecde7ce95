"""Gait metrics, the gaits each preset produces (docs/network.md, "Insect gaits"), the transition run
wave -> 3/1 -> 1/1 -> 5/1, the quadruped, the gait diagram and `obbcpg gait`."""

from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest

from obbcpg import cli
from obbcpg.analysis import gait
from obbcpg.core import network
from obbcpg.analysis.gaitrun import run_gait
from obbcpg.plot.gait import gait_diagram

MODELS = Path(__file__).resolve().parents[2] / "models"

#: docs/network.md, "Insect gaits": swing onset phase (fraction of the cycle), L3 = 0
INSECT_PHASES = {
    "wave": {"L3": 0, "L2": F(1, 6), "L1": F(2, 6), "R3": F(1, 2), "R2": F(4, 6), "R1": F(5, 6)},
    "tetrapod": {"L3": 0, "L2": F(1, 3), "L1": F(2, 3), "R3": F(1, 3), "R2": F(2, 3), "R1": 0},
    "tripod": {"L3": 0, "L2": F(1, 2), "L1": 0, "R3": F(1, 2), "R2": 0, "R1": F(1, 2)},
}


def cyclic_distance(a, b):
    d = (F(a) - F(b)) % 1
    return min(d, 1 - d)


@pytest.fixture(scope="module")
def hexapod():
    return network.load(MODELS / "hexapod.toml")


def preset_metrics(net, name, exact, updates=120):
    run = run_gait(net, name, (), updates, exact)
    return run.segments[0].metrics


# -- metrics on hand-made traces --------------------------------------------------------------
def test_latch_keeps_the_neuron_that_fired_last():
    swing = np.array([[0], [1], [0], [0], [0], [1]])
    stance = np.array([[0], [0], [0], [1], [0], [1]])
    # before any firing: stance; a silent update keeps the last state; both firing counts as swing
    assert gait.latch(swing, stance)[:, 0].tolist() == [False, True, True, False, False, True]


def test_metrics_of_a_two_leg_alternation_with_a_transient():
    # leg a: 3 updates stance, 1 swing; leg b half a cycle later; a 3-update silent transient first
    a_sw = [0, 0, 0] + [0, 0, 0, 1] * 6
    a_st = [0, 0, 0] + [1, 1, 1, 0] * 6
    b_sw = [0, 0, 0] + [0, 1, 0, 0] * 6
    b_st = [1, 0, 0] + [1, 0, 1, 1] * 6
    m = gait.gait_metrics(np.array([a_sw, b_sw]).T, np.array([a_st, b_st]).T, ("a", "b"))
    assert m.period == 4
    assert m.convergence == 3
    assert m.duty == {"a": F(3, 4), "b": F(3, 4)}
    assert m.phase == {"a": 0, "b": F(2, 4)}
    assert m.phase_lag[0, 1] == F(1, 2) and m.phase_lag[1, 0] == F(1, 2)
    assert m.swing_groups == (("a",), ("b",))  # from the reference leg (the first), though b swings first
    assert gait.gait_metrics(np.array([a_sw, b_sw]).T, np.array([a_st, b_st]).T, ("a", "b"),
                             reference="b").swing_groups == (("b",), ("a",))
    assert m.silent == {"a": 3, "b": 2}
    assert m.min_stance == 1 and m.min_stance_all == 1


def test_phase_lag_follows_the_definition():
    # onsets a at 0, b at 1, c at 3 in a period of 4: phi_ab = ((t_b - t_a) / T) mod 1
    sw = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 0], [0, 0, 1]] * 4)
    st = 1 - sw
    m = gait.gait_metrics(sw, st, ("a", "b", "c"))
    assert m.phase_lag[0, 2] == F(3, 4) and m.phase_lag[2, 0] == F(1, 4) and m.phase_lag[1, 2] == F(1, 2)


def test_a_trace_that_never_settles_has_no_period():
    rng = np.random.default_rng(1)
    sw = rng.integers(0, 2, (40, 2))
    m = gait.gait_metrics(sw, 1 - sw)
    assert not m.settled and m.duty is None and m.period is None


def test_metrics_reject_non_binary_outputs():
    with pytest.raises(ValueError, match="swing: outputs must be 0 or 1, found 0.5"):
        gait.gait_metrics(np.full((4, 1), 0.5), np.zeros((4, 1)))


def test_float_outputs_from_an_fmu_are_read_like_bools(hexapod):
    run = run_gait(hexapod, "wave", (), 60, exact=False)
    sw, st = hexapod.leg_arrays(run.trace.v)
    as_bool = gait.gait_metrics(sw, st, hexapod.legs, reference="L3")
    as_float = gait.gait_metrics(sw.astype(float), st.astype(float), hexapod.legs, reference="L3")
    assert as_bool.duty == as_float.duty and as_bool.phase == as_float.phase


# -- the hexapod's gaits (measured on the network's own output) ----------------------------------
@pytest.mark.parametrize("exact", [True, False], ids=["exact", "float"])
def test_wave_5_1(hexapod, exact):
    m = preset_metrics(hexapod, "wave", exact)
    assert m.period == 6
    assert set(m.duty.values()) == {F(5, 6)}
    assert m.swing_counts == (1,) * 6  # exactly one leg in swing at every update
    assert m.min_stance == 5
    # swing onsets back to front on each side: hind, then middle a sixth later, then front
    for side in "LR":
        assert m.phase_lag[hexapod.legs.index(f"{side}3"), hexapod.legs.index(f"{side}2")] == F(1, 6)
        assert m.phase_lag[hexapod.legs.index(f"{side}2"), hexapod.legs.index(f"{side}1")] == F(1, 6)
    for leg, phase in INSECT_PHASES["wave"].items():
        assert cyclic_distance(m.phase[leg], phase) <= F(1, 12), leg
    assert set(m.silent.values()) == {0}


@pytest.mark.parametrize("exact", [True, False], ids=["exact", "float"])
def test_tetrapod_2_1(hexapod, exact):
    m = preset_metrics(hexapod, "tetrapod", exact)
    assert m.period == 3
    assert set(m.duty.values()) == {F(2, 3)}
    assert m.swing_counts == (2, 2, 2)
    assert m.min_stance == 4
    for leg, phase in INSECT_PHASES["tetrapod"].items():
        assert cyclic_distance(m.phase[leg], phase) <= F(1, 12), leg


@pytest.mark.parametrize("exact", [True, False], ids=["exact", "float"])
def test_tripod_1_1(hexapod, exact):
    m = preset_metrics(hexapod, "tripod", exact)
    assert m.period == 2
    assert set(m.duty.values()) == {F(1, 2)}
    assert m.swing_groups == (("L1", "L3", "R2"), ("L2", "R1", "R3"))
    assert m.min_stance == 3
    for leg, phase in INSECT_PHASES["tripod"].items():
        assert cyclic_distance(m.phase[leg], phase) <= F(1, 12), leg


@pytest.mark.parametrize("exact", [True, False], ids=["exact", "float"])
def test_medium_3_1_is_a_four_beat_gait_not_a_canonical_tetrapod(hexapod, exact):
    m = preset_metrics(hexapod, "medium", exact)
    assert m.period == 4
    assert set(m.duty.values()) == {F(3, 4)}
    assert m.swing_groups == (("L3", "R2"), ("L2", "R1"), ("L1",), ("R3",))
    assert m.swing_counts == (2, 2, 1, 1)
    assert m.min_stance == 4
    # still back to front on each side, a quarter cycle per segment
    assert (m.phase["L3"], m.phase["L2"], m.phase["L1"]) == (0, F(1, 4), F(1, 2))
    assert (m.phase["R3"], m.phase["R2"], m.phase["R1"]) == (F(3, 4), 0, F(1, 4))


def test_the_wave_check_fails_on_a_broken_wave(tmp_path):
    # R1 given R3's count and ranked before it: both swing at update 3 (they are not neighbours)
    path = tmp_path / "broken.toml"
    path.write_text((MODELS / "hexapod.toml").read_text()
                    .replace("E_R1-F_R1 = 5", "E_R1-F_R1 = 3")
                    .replace('"F_L1", "F_R3", "F_R2", "F_R1"]', '"F_L1", "F_R1", "F_R3", "F_R2"]'))
    m = preset_metrics(network.load(path), "wave", exact=False)
    assert m.swing_counts != (1,) * 6 and m.min_stance == 4
    assert cyclic_distance(m.phase["R1"], INSECT_PHASES["wave"]["R1"]) > F(1, 12)


def test_flexor_glue_restores_the_wave_order_after_a_misplaced_count(tmp_path):
    # the same wrong count with the wave's order: F_R1 must wait for F_R2 across their edge,
    # so R1 idles (both neurons silent) for two updates and then falls into its wave slot
    path = tmp_path / "nudged.toml"
    path.write_text((MODELS / "hexapod.toml").read_text().replace("E_R1-F_R1 = 5", "E_R1-F_R1 = 3"))
    m = preset_metrics(network.load(path), "wave", exact=False)
    assert (m.convergence, m.silent["R1"], m.swing_counts) == (5, 2, (1,) * 6)
    assert m.phase["R1"] == INSECT_PHASES["wave"]["R1"]


# -- the transition run wave -> 3/1 -> 1/1 -> 5/1 ----------------------------------------------
@pytest.fixture(scope="module", params=[True, False], ids=["exact", "float"])
def transition_run(hexapod, request):
    return run_gait(hexapod, "wave", ("60:3/1", "120:1/1", "180:5/1"), 240, exact=request.param)


def test_transition_run_segments(transition_run):
    wave, medium, fast, back = (s.metrics for s in transition_run.segments)
    assert [s.label for s in transition_run.segments] == ["wave 5/1", "3/1", "1/1", "5/1"]
    assert (wave.period, wave.convergence, set(wave.duty.values())) == (6, 0, {F(5, 6)})
    # 3/1: the four-beat pattern of the `medium` preset, up to a shift in time
    assert (medium.period, medium.convergence, set(medium.duty.values())) == (4, 2, {F(3, 4)})
    assert set(map(frozenset, medium.swing_groups)) == {
        frozenset({"L3", "R2"}), frozenset({"L2", "R1"}), frozenset({"L1"}), frozenset({"R3"})}
    # 1/1: a tripod after 10 updates in which legs fall silent
    assert (fast.period, fast.convergence, set(fast.duty.values())) == (2, 10, {F(1, 2)})
    assert set(map(frozenset, fast.swing_groups)) == {frozenset({"L1", "L3", "R2"}), frozenset({"L2", "R1", "R3"})}
    assert fast.silent == {"L1": 8, "L2": 4, "L3": 0, "R1": 8, "R2": 4, "R3": 2}
    # back at 5/1 at once, duty 5/6 again -- but the tripod groups still swing together
    assert (back.period, back.convergence, set(back.duty.values())) == (6, 0, {F(5, 6)})
    assert set(map(frozenset, back.swing_groups)) == {frozenset({"L1", "L3", "R2"}), frozenset({"L2", "R1", "R3"})}
    assert back.min_stance == 3 and wave.min_stance == 5
    assert sum(wave.silent.values()) == sum(medium.silent.values()) == sum(back.silent.values()) == 0


def test_transition_table_and_diagram(transition_run, tmp_path):
    from obbcpg.plot.gait import run_diagram as write_diagram

    table = gait.format_table(transition_run.segments)
    assert "1/1  (updates 120..179: 60)" in table
    assert "converged after 10 updates; period 2 updates" in table
    png = write_diagram(transition_run, tmp_path / "gait.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- a second animal from data alone ---------------------------------------------------------
@pytest.fixture(scope="module")
def quadruped():
    return network.load(MODELS / "quadruped.toml")


@pytest.mark.parametrize("exact", [True, False], ids=["exact", "float"])
def test_quadruped_lateral_sequence_walk(quadruped, exact):
    # Hildebrand 1965: a walk has duty factor > 1/2; lateral sequence LH, LF, RH, RF with
    # the fore footfall a quarter cycle after the ipsilateral hind one (singlefoot)
    m = preset_metrics(quadruped, "walk", exact)
    assert quadruped.legs == ("LF", "RF", "LH", "RH")
    assert set(m.duty.values()) == {F(3, 4)}
    assert m.phase == {"LH": 0, "LF": F(1, 4), "RH": F(1, 2), "RF": F(3, 4)}
    assert m.min_stance == 3  # always three feet down


@pytest.mark.parametrize("exact", [True, False], ids=["exact", "float"])
def test_quadruped_trot(quadruped, exact):
    # trot: diagonal legs in phase, the two diagonals half a cycle apart, duty factor 1/2
    m = preset_metrics(quadruped, "trot", exact)
    assert set(m.duty.values()) == {F(1, 2)}
    assert m.phase == {"LH": 0, "RF": 0, "LF": F(1, 2), "RH": F(1, 2)}
    assert m.swing_groups == (("RF", "LH"), ("LF", "RH"))  # from the reference leg LH


def test_quadruped_walk_speeds_up_into_a_trot(quadruped):
    run = run_gait(quadruped, "walk", ("40:1/1",), 100)
    m = run.segments[1].metrics
    assert (m.period, m.convergence) == (2, 6)
    assert set(map(frozenset, m.swing_groups)) == {frozenset({"LF", "RH"}), frozenset({"RF", "LH"})}


# -- the gait diagram and the command ---------------------------------------------------------
def test_gait_diagram_writes_a_png(tmp_path):
    sw = np.array([[1, 0], [0, 1], [0, 0], [0, 0]] * 3)
    st = np.array([[0, 1], [1, 0], [1, 1], [0, 0]] * 3)
    path = gait_diagram(tmp_path / "sub" / "g.png", sw, st, ("a", "b"), [(4, "r = 1/1")], "test")
    assert path.stat().st_size > 1000


@pytest.fixture
def obbcpg(capsys):

    def run(*argv):
        code = cli.main(list(argv))
        out, err = capsys.readouterr()
        return code, out, err
    return run


def test_gait_command_prints_the_table_and_writes_the_diagram(obbcpg, tmp_path):
    png = tmp_path / "g.png"
    code, out, err = obbcpg("gait", "--model", str(MODELS / "hexapod.toml"), "--preset", "wave",
                            "--at", "60:3/1", "--at", "120:1/1", "--at", "180:5/1", "--out", str(png))
    assert code == 0, err
    assert "wave 5/1  (updates 0..59: 60)" in out and "5/1  (updates 180..240: 61)" in out
    assert "swing groups in onset order: {L3} {L2} {L1} {R3} {R2} {R1}" in out
    assert png.exists()


def test_gait_command_runs_the_quadruped_file(obbcpg, tmp_path):
    code, out, err = obbcpg("gait", "--model", str(MODELS / "quadruped.toml"), "--preset", "trot",
                            "--updates", "20", "--out", str(tmp_path / "q.png"))
    assert code == 0, err
    assert "swing groups in onset order: {RF,LH} {LF,RH}" in out


@pytest.mark.parametrize("argv, message", [
    (("--preset", "gallop"), "no preset 'gallop'; valid presets: wave, tetrapod, tripod, medium"),
    (("--at", "60:0/1"), "reversibility.flexor = 0"),
    (("--at", "sixty:3/1"), "transition 'sixty:3/1': the update 'sixty' is not a whole number"),
    (("--at", "60:wing=3"), "reversibility.wing: unknown group"),
    (("--at", "60:3/1", "--at", "50:1/1"), "update 50 is not after the previous one (60)"),
    (("--at", "999:3/1"), "update 999 outside 1..240"),
])
def test_gait_command_bad_input_exits_2(obbcpg, tmp_path, argv, message):
    code, out, err = obbcpg("gait", "--model", str(MODELS / "hexapod.toml"), "--out", str(tmp_path / "x.png"), *argv)
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1


def test_gait_command_missing_model_exits_2(obbcpg, tmp_path):
    code, _, err = obbcpg("gait", "--model", str(tmp_path / "none.toml"))
    assert code == 2 and "none.toml" in err
