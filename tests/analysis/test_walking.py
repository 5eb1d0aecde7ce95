"""The network core's hexapod gaits walking the leg model (no co-simulation)."""

import math

import numpy as np
import pytest

from obbcpg import cli
from obbcpg.core import network
from obbcpg.core.legs import LegModel, drive, load_leg_params
from obbcpg.analysis.walking import cpg_commands, walk
from obbcpg.paths import HEXAPOD, LEG_PARAMS

NET = network.load(HEXAPOD)
PARAMS = load_leg_params(LEG_PARAMS)
#: gait -> (cycle in CPG updates, legs always in stance), docs/network.md, "Insect gaits".
GAITS = {"wave": (6, 5), "tetrapod": (3, 4), "tripod": (2, 3)}


@pytest.fixture(scope="module")
def walks():
    return {gait: walk(gait, 0.1, 120, PARAMS, NET, comm_step=0.01) for gait in GAITS}


def test_network_gaits_walk_forward_ranked_wave_tetrapod_tripod(walks):
    speeds = {gait: w.mean_velocity() for gait, w in walks.items()}
    assert 0 < speeds["wave"] < speeds["tetrapod"] < speeds["tripod"]
    print("mean body speed at 0.1 s per CPG update (m/s):", {g: round(v, 5) for g, v in speeds.items()})


@pytest.mark.parametrize("gait", GAITS)
def test_network_gait_speed_is_stroke_times_legs_over_stance_legs(walks, gait):
    """Every swing reaches the front limit and every stance the rear one (0.1 s per update), so
    each cycle the body advances 6 legs * stroke / (legs in stance)."""
    cycle, stance_legs = GAITS[gait]
    w = walks[gait]
    steady = w.trace.time >= w.trace.time[-1] / 2
    assert np.all(w.trace.contact[steady].sum(axis=1) == stance_legs)
    assert w.duty_factor() == pytest.approx(stance_legs / 6, abs=1e-2)
    stroke = PARAMS.leg_length * (math.sin(PARAMS.angle_max) - math.sin(PARAMS.angle_min))
    assert w.mean_velocity() == pytest.approx(6 * stroke / stance_legs / (cycle * 0.1), rel=1e-6)


@pytest.mark.parametrize("update_period", [0.05, 0.2])
def test_ranking_holds_at_other_update_periods(update_period):
    speeds = [walk(g, update_period, 60, PARAMS, NET, comm_step=0.01 if update_period > 0.05 else 0.005).mean_velocity()
              for g in GAITS]
    assert 0 < speeds[0] < speeds[1] < speeds[2]


def test_ranking_is_lost_when_updates_outpace_the_legs():
    """At 0.02 s per update (shorter than the joint's 37 ms time constant) strokes shrink, the
    tripod's one-update stance most: documented in docs/legs.md, the reason for P >= 0.035 s."""
    speeds = {g: walk(g, 0.02, 120, PARAMS, NET).mean_velocity() for g in GAITS}
    assert 0 < speeds["tripod"] < speeds["wave"] < speeds["tetrapod"]


def test_contact_follows_the_cpg_neurons(walks):
    """Stance exactly while the extensor fires (the network never leaves a leg silent here)."""
    for w in walks.values():
        per_update = w.trace.contact[1:].reshape(len(w.extensor), -1, 6)  # records inside update k
        assert np.array_equal(per_update.min(axis=1), w.extensor)
        assert np.array_equal(per_update.max(axis=1), w.extensor)
        assert np.array_equal(w.flexor + w.extensor, np.ones_like(w.flexor))


def test_ranking_check_fails_when_flexor_and_extensor_are_swapped():
    """Miswired (CPG flexor to the retractor): one update of stance per cycle for every gait,
    so every gait pushes for 0.1 s per stroke and the ranking collapses."""
    speeds = []
    for gait in GAITS:
        flexor, extensor = cpg_commands(NET, gait, 60)
        speeds.append(drive(LegModel(PARAMS), extensor, flexor, 0.1, comm_step=0.01).mean_velocity(3.0))
    stroke = PARAMS.leg_length * (math.sin(PARAMS.angle_max) - math.sin(PARAMS.angle_min))
    assert speeds == pytest.approx([stroke / 0.1] * 3, rel=1e-9)  # all the same: no ranking


def test_walk_refuses_bad_arguments():
    with pytest.raises(ValueError, match="update_period = 0"):
        walk("tripod", 0)
    with pytest.raises(ValueError, match="updates = 1: must be a whole number >= 2"):
        walk("tripod", 0.1, 1)
    with pytest.raises(ValueError, match="no preset 'gallop'"):
        walk("gallop", 0.1, 10, PARAMS, NET)


@pytest.fixture
def obbcpg(capsys):

    def run(*argv):
        code = cli.main(list(argv))
        out, err = capsys.readouterr()
        return code, out, err
    return run


def test_walk_command_prints_speeds_and_writes_the_figure(obbcpg, tmp_path):
    png = tmp_path / "walk.png"
    code, out, err = obbcpg("walk", "--model", str(HEXAPOD), "--legs", str(LEG_PARAMS),
                            "--updates", "60", "--out", str(png))
    assert code == 0, err
    rows = {line.split()[0]: line.split()[1:] for line in out.splitlines()[2:5]}
    assert rows == {"wave": ["0.8333", "0.02877", "0.725", "7.855", "0"],
                    "tetrapod": ["0.6667", "0.07191", "0.725", "6.357", "0"],
                    "tripod": ["0.5000", "0.14383", "0.725", "2.740", "0"]}
    assert png.stat().st_size > 10_000


def test_walk_command_reports_a_bad_leg_file_in_one_line(obbcpg, tmp_path):
    bad = tmp_path / "legs.toml"
    bad.write_text(LEG_PARAMS.read_text().replace("value = 6.0e-7", "value = 0.0"))
    code, out, err = obbcpg("walk", "--model", str(HEXAPOD), "--legs", str(bad), "--updates", "10")
    assert code == 2
    assert err == f"obbcpg walk: {bad}: [parameters.damping] value: damping = 0.0: a physical parameter must be > 0 (N.m.s/rad)\n"
