"""The integer SMER engine (paper Section II.A, Fig. 1; docs/model.md, SMER)."""

import pytest

from obbcpg.core.smer import Smer
from obbcpg.core.topology import OBB, Topology


def test_fig1_cycle_of_four_orientations():
    transient, cycle = Smer(OBB, (3, 1), [(3, 0)]).cycle()
    assert transient == 0
    assert cycle == [{0}, {1}, {1}, {1}]  # i a sink once, j three times


@pytest.mark.parametrize("r_a, r_b", [(3, 12), (5, 1), (4, 6), (7, 7), (2, 9)])
def test_period_and_operation_counts_follow_the_reversibilities(r_a, r_b):
    import math

    g = math.gcd(r_a, r_b)
    transient, cycle = Smer(OBB, (r_a, r_b), [(r_a + r_b - g, 0)]).cycle()
    assert len(cycle) == (r_a + r_b) // g
    assert sum(0 in s for s in cycle) == r_b // g
    assert sum(1 in s for s in cycle) == r_a // g
    assert not any(s == {0, 1} for s in cycle)  # neighbours never operate together


def test_ring_of_three_never_runs_neighbours_together():
    ring = Topology.from_names("abc", [("a", "b"), ("b", "c"), ("c", "a")])
    _, cycle = Smer(ring, (2, 1, 1), [(2, 0), (1, 0), (0, 2)]).cycle()
    for sinks in cycle:
        for a, b in ring.edges:
            assert not {a, b} <= sinks
    assert set().union(*cycle) == {0, 1, 2}


def test_rule_1_violation_names_edge_and_numbers():
    with pytest.raises(ValueError, match=r"edge i-j breaks rule \(1\): e = 5 resources, needs 3 <= e <= 3"):
        Smer(OBB, (3, 1), [(3, 2)])


def test_rule_2_violation_names_edge_and_numbers():
    # r = (4, 6): gcd 2, f = 8; 9 resources split 3 + 6 give 2 + 6 = 8 usable: fine.
    Smer(OBB, (4, 6), [(3, 6)])
    with pytest.raises(ValueError, match=r"edge i-j breaks rule \(2\): held 3 \+ 5 gives 6 usable .* needs f .* = 8"):
        Smer(OBB, (4, 6), [(3, 5)])


def test_negative_resources_are_refused():
    with pytest.raises(ValueError, match=r"edge i-j: resources held = -1"):
        Smer(OBB, (3, 1), [(-1, 4)])
