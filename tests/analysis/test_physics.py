"""analysis.physics: the period and swing groups of a chattering contact pattern, and the mass of an MJCF."""

import numpy as np

from obbcpg.analysis.physics import cycle, cycle_text, mjcf_mass
from obbcpg.paths import MODELS

LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")
TRIPOD = np.array([[1, 0, 1, 0, 1, 0], [0, 1, 0, 1, 0, 1]], dtype=bool)  # in the air: {L1,L3,R2}, {L2,R1,R3}


def test_a_clean_tripod_has_period_2_and_its_two_groups():
    air = np.tile(TRIPOD, (10, 1))
    assert cycle(air, LEGS) == (2, [("L1", "L3", "R2"), ("L2", "R1", "R3")])
    assert cycle_text(cycle(air, LEGS)) == "2 upd: {L1,L3,R2} {L2,R1,R3}"


def test_one_chattering_contact_changes_neither_period_nor_groups():
    air = np.tile(TRIPOD, (10, 1))
    air[7, 0] = not air[7, 0]  # L1 touches down for one update of its swing
    assert cycle(air, LEGS) == (2, [("L1", "L3", "R2"), ("L2", "R1", "R3")])


def test_a_wave_is_found_with_its_period_6_and_starts_at_a_group_after_an_empty_update():
    wave = np.zeros((6, 6), dtype=bool)
    for k, leg in enumerate((2, 1, 0, 5, 4, 3)):  # L3 L2 L1 R3 R2 R1, one at a time
        wave[k, leg] = True
    found = cycle(np.tile(wave, (5, 1)), LEGS)
    assert found[0] == 6 and sorted(found[1]) == sorted((leg,) for leg in LEGS)
    assert cycle(np.zeros((3, 6), dtype=bool), LEGS) is None  # too short to tell


def test_the_cycle_starts_where_the_reference_leg_lifts_as_the_gait_summary_s_onset_order():
    wave = np.zeros((6, 6), dtype=bool)
    for k, leg in enumerate((1, 0, 5, 4, 3, 2)):  # L2 L1 R3 R2 R1 L3: the wave, seen from L2's swing
        wave[k, leg] = True
    air = np.tile(wave, (5, 1))
    assert cycle(air, LEGS, "L3")[1] == [("L3",), ("L2",), ("L1",), ("R3",), ("R2",), ("R1",)]
    assert cycle(air, LEGS, "R1")[1][0] == ("R1",)
    assert cycle(np.tile(TRIPOD, (10, 1)), LEGS, "L2")[1] == [("L2", "R1", "R3"), ("L1", "L3", "R2")]


def test_the_mjcf_weighs_the_animal_of_full_and_tu():
    assert abs(mjcf_mass(MODELS / "mujoco_hexapod.xml") - 0.83e-3) < 1e-15
