"""Network files (models/*.toml): loading, presets, bad input, start-up deadlock check,
exact-vs-float firing, and the SMER engine on the same graph (docs/model.md, docs/network.md)."""

from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest

from obbcpg.analysis import smerlink
from obbcpg.core import network
from obbcpg.core.params import EdgeParams
from obbcpg.core.simulate import periodic_orbit, simulate

MODELS = Path(__file__).resolve().parents[2] / "models"
HEXAPOD = MODELS / "hexapod.toml"
QUADRUPED = MODELS / "quadruped.toml"


@pytest.fixture(scope="module")
def hexapod():
    return network.load(HEXAPOD)


def edited(tmp_path, old, new, source=HEXAPOD):
    """A copy of a model file with one piece of text replaced (it must be there)."""
    text = source.read_text()
    assert old in text, old
    path = tmp_path / "broken.toml"
    path.write_text(text.replace(old, new, 1))
    return path


# -- the API the FMU builds on ------------------------------------------------------------
def test_hexapod_has_six_legs_each_a_flexor_extensor_edge(hexapod):
    assert hexapod.legs == ("L1", "L2", "L3", "R1", "R2", "R3")
    names = hexapod.topology.neurons
    for leg in hexapod.legs:
        assert names[hexapod.flexor[leg]] == f"F_{leg}"
        assert names[hexapod.extensor[leg]] == f"E_{leg}"
        assert (hexapod.flexor[leg], hexapod.extensor[leg]) in hexapod.topology.edges
    assert hexapod.groups["flexor"] == tuple(f"F_{leg}" for leg in hexapod.legs)
    # 6 flexor-extensor edges + the 7 ladder rungs and rails between flexors
    assert len(hexapod.topology.edges) == 13


def test_presets_include_the_papers_slow_and_medium(hexapod):
    assert {"wave", "tetrapod", "tripod", "medium"} <= set(hexapod.preset_names)
    assert hexapod.preset("wave").r_by_group == {"flexor": 5, "extensor": 1}
    assert hexapod.preset("tetrapod").r_by_group == {"flexor": 2, "extensor": 1}
    assert hexapod.preset("tripod").r_by_group == {"flexor": 1, "extensor": 1}
    assert hexapod.preset("medium").r_by_group == {"flexor": 3, "extensor": 1}


def test_reversibilities_per_neuron_follow_the_groups(hexapod):
    r = hexapod.reversibilities({"flexor": 5, "extensor": 1})
    assert [r[hexapod.flexor[leg]] for leg in hexapod.legs] == [5] * 6
    assert [r[hexapod.extensor[leg]] for leg in hexapod.legs] == [1] * 6


@pytest.mark.parametrize("value", [0, -2])
def test_reversibility_not_positive_names_group_and_value(hexapod, value):
    with pytest.raises(ValueError, match=rf"reversibility\.extensor = {value}"):
        hexapod.reversibilities({"flexor": 5, "extensor": value})


def test_reversibility_of_unknown_group_is_refused(hexapod):
    with pytest.raises(ValueError, match=r"reversibility\.wing: unknown group \(groups: flexor, extensor\)"):
        hexapod.reversibilities({"flexor": 5, "extensor": 1, "wing": 2})


# -- how preset potentials are derived -----------------------------------------------------
def test_preset_potentials_are_smer_counts_at_mid_lattice(hexapod):
    wave = hexapod.preset("wave")
    names = hexapod.topology.neurons
    e = hexapod.topology.edges.index((hexapod.flexor["L1"], hexapod.extensor["L1"]))
    # E_L1 holds 2 of r_F + r_E - 1 = 5 resources, so F_L1 holds 3:
    # M_F = theta_F + (3 - 5 + 1/2) / r' = 1 - 0.15 (theta_F = 5/5, r' = 10)
    assert wave.held[e] == (3, 2)
    assert wave.potentials[e] == (F("0.85"), F("0.15"))
    # a ladder rung pointed at the leg earlier in `order`: L3 before R3, so F_L3 holds 5 + 2 of 9
    e = hexapod.topology.edges.index((hexapod.flexor["L3"], hexapod.flexor["R3"]))
    assert names[hexapod.topology.edges[e][0]] == "F_L3"
    assert wave.held[e] == (7, 2)
    assert wave.potentials[e] == (F("1.25"), F("-0.25"))
    for (a, b), (m_a, m_b) in zip(hexapod.topology.edges, wave.potentials):
        p = EdgeParams.derive(5 if a < 6 else 1, 5 if b < 6 else 1)
        assert m_a + m_b == 1
        # half a lattice step (r_a / r' units of 1/r') away from each threshold: never a tie
        assert (m_a - p.theta_a) * p.r_prime % 1 == F(1, 2)


def test_every_preset_is_a_periodic_orbit_where_every_neuron_fires(hexapod):
    periods = {"wave": 6, "tetrapod": 3, "tripod": 2, "medium": 4}
    for name, period in periods.items():
        orbit = hexapod.preset(name).orbit
        assert (orbit.transient, orbit.period) == (0, period)
        r_f = hexapod.preset(name).r_by_group["flexor"]
        # per cycle each flexor fires once and each extensor r_F times (SMER: r_j/gcd, r_i/gcd)
        assert orbit.fired == (1,) * 6 + (r_f,) * 6


# -- exact and fast arithmetic --------------------------------------------------------------
@pytest.mark.parametrize("model", [HEXAPOD, QUADRUPED])
def test_exact_and_float_fire_alike_for_every_preset(model):
    net = network.load(model)
    for name in net.preset_names:
        preset = net.preset(name)
        r = net.reversibilities(preset.r_by_group)
        exact = simulate(net.topology, r, preset.potentials, 3000, exact=True)
        fast = simulate(net.topology, r, preset.potentials, 3000)
        assert np.array_equal(exact.v, fast.v), name


def test_exact_and_float_fire_alike_through_transitions(hexapod):
    wave = hexapod.preset("wave")
    schedule = {k: hexapod.reversibilities({"flexor": f, "extensor": 1})
                for k, f in ((60, 3), (120, 1), (180, 5), (400, 2), (700, 5))}
    r = hexapod.reversibilities(wave.r_by_group)
    exact = simulate(hexapod.topology, r, wave.potentials, 1000, schedule, exact=True)
    fast = simulate(hexapod.topology, r, wave.potentials, 1000, schedule)
    assert np.array_equal(exact.v, fast.v)


# -- SMER engine on the same graph ----------------------------------------------------------
@pytest.mark.parametrize("model", [HEXAPOD, QUADRUPED])
def test_neural_network_fires_like_smer_from_every_preset(model):
    net = network.load(model)
    for name in net.preset_names:
        preset = net.preset(name)
        r = net.reversibilities(preset.r_by_group)
        # the orbit has no transient, so agreeing over two periods is agreeing forever
        comparison = smerlink.compare(net.topology, r, preset.held, 2 * preset.orbit.period)
        assert comparison.first_difference is None, name
        assert all(comparison.neural), f"{name}: some update with no neuron firing"


def test_smer_and_neural_part_when_start_is_off_lattice():
    # Table 1's decimal start 0.66 / 0.34 is no SMER configuration: 43.5 resources on i's side
    from obbcpg.core.topology import OBB

    assert smerlink.potentials_to_held(OBB, (3, 12), [(F("0.66"), F("0.34"))]) == [(F("43.5"), F("-29.5"))]
    assert smerlink.off_lattice(OBB, (3, 12), [(F("0.66"), F("0.34"))])


def test_a_slowing_transition_lands_on_the_smer_lattice_a_speeding_one_leaves_debts(hexapod):
    wave = hexapod.preset("wave")
    r = {f: hexapod.reversibilities({"flexor": f, "extensor": 1}) for f in (1, 3, 5)}
    trace = simulate(hexapod.topology, r[5], wave.potentials, 200, {60: r[3], 120: r[1], 180: r[5]}, exact=True)
    # 5/1 -> 3/1: the state in the new parameters is whole counts, two of them negative
    assert smerlink.off_lattice(hexapod.topology, r[3], trace.exact_M[60]) == [
        ("F_R1-E_R1", -2, 5), ("F_R2-E_R2", -1, 4)]
    # the debts are repaid within two updates: a SMER state again from update 62 on
    assert smerlink.off_lattice(hexapod.topology, r[3], trace.exact_M[61])
    assert not smerlink.off_lattice(hexapod.topology, r[3], trace.exact_M[62])
    # 1/1 -> 5/1: raising r_F only adds spare resources, the state is a legal 5/1 SMER state
    assert not smerlink.off_lattice(hexapod.topology, r[5], trace.exact_M[180])


def test_return_to_slow_keeps_tripod_grouping_for_ever(hexapod):
    """The hysteresis: the state reached after 1/1, run on at 5/1, is a periodic orbit
    in which the tripod groups still swing together (not the wave's one leg at a time)."""
    wave = hexapod.preset("wave")
    r = {f: hexapod.reversibilities({"flexor": f, "extensor": 1}) for f in (1, 3, 5)}
    trace = simulate(hexapod.topology, r[5], wave.potentials, 180, {60: r[3], 120: r[1], 180: r[5]}, exact=True)
    orbit = periodic_orbit(hexapod.topology, r[5], trace.exact_M[180])
    assert (orbit.transient, orbit.period) == (0, 6)
    v = simulate(hexapod.topology, r[5], trace.exact_M[180], 6, exact=True).v
    fl = {leg: v[:, hexapod.flexor[leg]] for leg in hexapod.legs}
    assert np.array_equal(fl["L1"], fl["R2"]) and np.array_equal(fl["L1"], fl["L3"])
    assert np.array_equal(fl["R1"], fl["L2"]) and np.array_equal(fl["R1"], fl["R3"])


# -- bad input ------------------------------------------------------------------------------
def test_unknown_neuron_in_an_edge(tmp_path):
    path = edited(tmp_path, '["F_L3", "F_R3"],', '["F_L3", "F_R4"],')
    with pytest.raises(ValueError, match=r"broken\.toml: edges\[12\] = \['F_L3', 'F_R4'\]: unknown neuron 'F_R4'"):
        network.load(path)


def test_duplicate_edge(tmp_path):
    path = edited(tmp_path, '["F_L3", "F_R3"],', '["F_R2", "F_L2"],')
    with pytest.raises(ValueError, match=r"broken\.toml: edges\[12\] = \['F_R2', 'F_L2'\]: duplicate of edges\[11\]"):
        network.load(path)


@pytest.mark.parametrize("value", ["0", "-1"])
def test_preset_reversibility_not_positive(tmp_path, value):
    path = edited(tmp_path, "r = { flexor = 2, extensor = 1 }", f"r = {{ flexor = {value}, extensor = 1 }}")
    with pytest.raises(ValueError, match=rf"broken\.toml: presets\.tetrapod\.r\.flexor = {value}: .* >= 1"):
        network.load(path)


def test_unknown_preset_lists_the_valid_ones(hexapod):
    with pytest.raises(ValueError, match=r"hexapod\.toml: no preset 'gallop'; valid presets: wave, tetrapod, tripod, medium"):
        hexapod.preset("gallop")


def test_held_count_out_of_range(tmp_path):
    path = edited(tmp_path, "E_R1-F_R1 = 5", "E_R1-F_R1 = 6")
    with pytest.raises(ValueError, match=r"presets\.wave\.held\.E_R1-F_R1 = 6: must be a whole number in 0\.\.5"):
        network.load(path)


def test_held_on_an_edge_that_does_not_exist(tmp_path):
    path = edited(tmp_path, "E_R1-F_R1 = 5", "E_R1-F_L1 = 5")
    with pytest.raises(ValueError, match=r"presets\.wave\.held\.E_R1-F_L1: no such edge"):
        network.load(path)


def test_edge_without_resources(tmp_path):
    path = edited(tmp_path, 'order = ["F_L3", "F_L2", "F_L1", "F_R3", "F_R2", "F_R1"]',
                  'order = ["F_L3", "F_L2", "F_L1", "F_R3", "F_R2"]')
    with pytest.raises(ValueError, match=r"presets\.wave: edge F_R1-F_R2 has no resources: .* 'F_R1' in order"):
        network.load(path)


def test_deadlocking_preset_is_reported_at_load_naming_the_neuron(tmp_path):
    # ladder square L1-L2-R2-R1 oriented in a cycle: each flexor lacks resources on one edge,
    # so none of them can ever hand any over (a deliberately broken model)
    path = edited(tmp_path, "E_R1-F_R1 = 5 }",
                  "E_R1-F_R1 = 5, F_L2-F_L1 = 7, F_R2-F_L2 = 7, F_R1-F_R2 = 7, F_L1-F_R1 = 7 }")
    with pytest.raises(ValueError, match=r"broken\.toml: presets\.wave: neuron F_L1 never fires: after 9 updates the network repeats a cycle of 1 without it"):
        network.load(path)


def test_check_start_names_a_starving_neuron(hexapod):
    # the tripod's start state run with the wave's reversibilities is fine ...
    tripod = hexapod.preset("tripod")
    assert hexapod.check_start(hexapod.reversibilities({"flexor": 5, "extensor": 1}), tripod.potentials).period == 6
    # ... but an edge pair on its thresholds (M_E = 0 exactly, M_F = 1) leaves that leg silent
    potentials = list(tripod.potentials)
    potentials[0] = (F(1), F(0))
    with pytest.raises(ValueError, match="start state: neuron F_L1 never fires"):
        hexapod.check_start(hexapod.reversibilities({"flexor": 1, "extensor": 1}), potentials)


def test_not_toml(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text("edges = [\n")
    with pytest.raises(ValueError, match="x.toml: not valid TOML"):
        network.load(path)
