"""The replay behind `obbcpg animate`: frames agree with the recorded run and with SMER; the GIF."""

from fractions import Fraction

import numpy as np
import pytest
from PIL import Image

from obbcpg import cli
from obbcpg.analysis.replay import replay
from obbcpg.conformance.crosscheck import read_table
from obbcpg.cosim.scenario import load_scenario
from conftest import SCENARIOS  # noqa: E402

LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")


@pytest.fixture(scope="module")
def transitions(fmus):
    """The transitions scenario and its reference trace, read as a result."""
    table = read_table(SCENARIOS / "hexapod_transitions_ref.csv")
    return load_scenario(SCENARIOS / "hexapod_transitions.toml"), table


def columns(table):
    return dict(zip(table.names, table.values.T))


def test_frames_show_what_the_csv_holds_and_firing_neurons_hold_their_resources(transitions):
    scenario, table = transitions
    times = [19.95, 20.55, 40.25, 40.75, 59.0]
    movie = replay(scenario, table.time, columns(table), times)
    net = movie.network
    for frame in movie.frames:
        row = np.searchsorted(table.time, frame.t + 1e-9, side="right") - 1
        value = dict(zip(table.names, table.values[row]))
        assert frame.stance == tuple(value[f"legs.contact_{leg}"] == 1 for leg in LEGS)
        assert frame.margin == value["legs.stability_margin"]
        fired = {f"{'F' if kind == 'flexor' else 'E'}_{leg}" for leg in LEGS for kind in ("flexor", "extensor")
                 if value[f"cpg.{kind}_{leg}"] == 1}
        assert frame.firing == fired
        r = dict(zip(net.topology.neurons, frame.reversibilities))
        holds_all = {n for n in net.topology.neurons
                     if all(frame.held[e][side] > r[n] - Fraction(1, 2) for e, edge in enumerate(net.topology.edges)
                            for side, end in enumerate(edge) if net.topology.neurons[end] == n)}
        assert frame.firing == holds_all, frame.t  # whole counts: holds r on every edge; off the lattice too
    assert [f.segment for f in movie.frames] == ["start", "medium 3/1", "tripod 1/1", "tripod 1/1", "tripod 1/1"]
    assert movie.frames[3].since_transition == pytest.approx(0.75)


def test_a_result_that_is_not_a_run_of_the_scenario_is_refused(transitions):
    scenario, table = transitions
    changed = columns(table)
    changed["cpg.flexor_R3"] = 1 - changed["cpg.flexor_R3"]
    with pytest.raises(ValueError, match=r"cpg.flexor_R3 at t = 0 s is 1, the exact network of .* gives 0: not a run"):
        replay(scenario, table.time, changed, [1.0])


def test_animate_command_writes_a_gif_of_the_window(transitions, tmp_path, capsys):
    gif = tmp_path / "t.gif"
    assert cli.main(["animate", str(SCENARIOS / "hexapod_transitions_ref.csv"), "--scenario",
                     str(SCENARIOS / "hexapod_transitions.toml"), "--out", str(gif),
                     "--window", "40.5:40.8", "--frame-step", "0.1", "--still", "40.6"]) == 0
    assert f"wrote {gif}" in capsys.readouterr().out
    with Image.open(gif) as image:
        assert image.format == "GIF" and image.n_frames == 3
    assert (tmp_path / "t_still.png").read_bytes()[:4] == b"\x89PNG"
