"""The period finder (`analysis.gait.steady_period`) and the gait summaries at segment ends,
against the exact network: the true period and convergence of a segment come from running
the exact core on to its periodic orbit (`core.simulate.periodic_orbit`), then the finder is
given the segment cut at every row around the limit of two periods."""

from fractions import Fraction

import numpy as np
import pytest

from obbcpg.analysis import gait
from obbcpg.analysis.gaitrun import run_gait
from obbcpg.analysis.measures import deadlocked, gait_name, network_gait
from obbcpg.core.exact import ExactCpg
from obbcpg.core.network import load
from obbcpg.core.simulate import periodic_orbit
from obbcpg.paths import HEXAPOD

NET = load(HEXAPOD)
#: M_a of each edge (over 10^6) of a random start that deadlocks at 5/1 after 26 updates with
#: every leg in stance: no neuron fires again (random.Random(1)'s third draw, as the sweep draws).
DEADLOCK = [2209, 729634, 467023, 279268, 756590, 840776, 239875, 619870, 991189, 107193, 945216, 332850, 32076]
SLOW, FAST = {"flexor": 5, "extensor": 1}, {"flexor": 1, "extensor": 1}


def deadlock_start():
    return [(Fraction(m, 10**6), 1 - Fraction(m, 10**6)) for m in DEADLOCK]


def exact_segment(r0, potentials, switch: int, r1):
    """(rows of flexor|extensor outputs from update 0 on, convergence, period): the segment from
    update `switch` under `r1` (r0 before), run exactly until its state has cycled three times.
    The truth: the outputs' period divides the state's; convergence counts from `switch`."""
    cpg = ExactCpg(NET.topology, NET.reversibilities(r0), potentials)
    v = [cpg.v] + [cpg.step() for _ in range(1, switch)]
    r = NET.reversibilities(r1)
    orbit = periodic_orbit(NET.topology, r, [tuple(pair) for pair in cpg.M])
    v += [cpg.step(r)] + [cpg.step() for _ in range(orbit.transient + 3 * orbit.period)]
    rows = np.concatenate(NET.leg_arrays(np.array(v)), axis=1)
    cycle = rows[-orbit.period:]
    period = min(p for p in range(1, orbit.period + 1)
                 if orbit.period % p == 0 and (cycle == rows[len(rows) - orbit.period - p: len(rows) - p]).all())
    differ = np.flatnonzero((rows[switch:-period] != rows[switch + period:]).any(axis=1))
    return rows, (int(differ[-1]) + 1 if len(differ) else 0), period


CASES = {  # name: (start preset or None for DEADLOCK's potentials, r0, update of the switch, r1)
    "tetrapod -> 5/1: every foot down (all extensors firing) 3 updates of 6": ("tetrapod", None, 150, SLOW),
    "wave -> 1/1: a long convergence (15 updates, period 2)": ("wave", None, 60, FAST),
    "wave -> 2/1: convergence 12, period 3": ("wave", None, 60, {"flexor": 2, "extensor": 1}),
    "the wave, steady from its first update": ("wave", None, 1, SLOW),
    "a deadlock: every leg in stance, no neuron fires after update 26": (None, SLOW, 1, SLOW),
}


def case_rows(name):
    preset, r0, switch, r1 = CASES[name]
    start = NET.preset(preset) if preset else None
    return exact_segment(start.r_by_group if start else r0, start.potentials if start else deadlock_start(),
                         switch, r1), switch


@pytest.mark.parametrize("name", CASES)
def test_every_segment_end_around_two_periods_gives_the_true_period_or_none(name):
    (rows, convergence, period), switch = case_rows(name)
    first = switch + convergence + 2 * period - 1  # one row short of two steady periods
    for stop in range(first, first + 3 * period + 2):  # every phase: mid-swing, every foot down
        want = (convergence, period) if stop - switch - convergence >= 2 * period else None
        assert gait.steady_period(rows[switch:stop]) == want, f"segment {switch}..{stop - 1}"


def test_the_issue_s_gait_run_ends_on_every_foot_down_and_reads_the_wave_s_period():
    # obbcpg gait --preset tetrapod --at 150:5/1 --updates 298 printed period 1, least in stance 6
    all_down = []
    for updates in range(292, 304):  # every end phase, twice
        run = run_gait(NET, "tetrapod", ["150:5/1"], updates, exact=True)
        swing, stance = NET.leg_arrays(run.trace.v)
        m = run.segments[-1].metrics
        assert (m.period, m.convergence, m.min_stance) == (6, 0, 4), updates
        assert set(m.duty.values()) == {Fraction(5, 6)}
        if stance[-2:].all() and not swing[-2:].any():  # the last two rows: every extensor fires, no flexor
            all_down.append(updates)
    assert 298 in all_down and len(all_down) == 4


def test_a_deadlock_is_period_1_with_every_leg_in_stance_from_two_rows_on():
    (rows, convergence, period), switch = case_rows("a deadlock: every leg in stance, no neuron fires after update 26")
    assert (switch + convergence, period) == (26, 1) and not rows[26:].any() and rows[25].any()
    swing, stance = rows[:, :6], rows[:, 6:]
    for stop, settled in ((27, False), (28, True), (len(rows), True)):
        m = gait.gait_metrics(swing, stance, NET.legs, stop=stop, reference=NET.reference_leg)
        assert m.settled == settled, stop
        if settled:
            assert (m.convergence, m.period, m.min_stance) == (26, 1, 6)
            assert set(m.duty.values()) == {1} and deadlocked(m) and gait_name(m, {}) == "deadlock"


def test_a_network_base_settles_after_a_long_convergence_with_two_periods_to_spare():
    # The wave's start state at 1/1: 15 updates to the tripod (period 2). The steady cycles
    # are 4 of the 20 rows: enough (a share of the rows, as before, would refuse them).
    r = NET.reversibilities(FAST)
    wave = NET.preset("wave").potentials
    rows, convergence, period = exact_segment(FAST, wave, 1, FAST)
    assert period == 2 and convergence >= 10
    updates = convergence + 2 * period  # rows 0..updates: the start state then `updates` updates
    m = network_gait(NET, r, wave, updates)
    assert (m.convergence, m.period) == (convergence + 1, 2)  # counted from update 0, the start state
    assert not network_gait(NET, r, wave, updates - 1).settled


def test_a_tail_of_equal_rows_inside_a_cycle_is_not_a_period():
    # Period 6, one swing update per cycle, cut after five stance updates: the last five rows
    # are equal; lag 6 is verified over 49 rows, lag 1 over 4.
    rows = np.array([[k % 6 == 0] for k in range(60)])
    assert gait.steady_period(rows) == (0, 6)
    assert gait.steady_period(rows[:11]) is None and gait.steady_period(rows[:12]) == (0, 6)
    assert gait.steady_period(np.zeros((2, 3))) == (0, 1) and gait.steady_period(np.zeros((1, 3))) is None


def test_a_steady_gait_after_a_glitch_is_not_outdone_by_a_lag_across_the_glitch():
    # Contacts of a MuJoCo tripod (r 1/1, 0.2 s per update; physics_map sweep): alternating,
    # chattering at updates 30..38, alternating again. Lag 20 matches updates 19..29 with
    # 39..49 (11 rows), more than lag 2's 9 -- but those rows lie in lag 2's tail.
    a, b = [1, 0, 1, 0, 1, 0], [0, 1, 0, 1, 0, 1]
    glitch = ["000101", "101010", "010100", "100010", "010101", "100010", "010101", "101010", "010100"]
    rows = np.array([b if k % 2 == 0 else a for k in range(30)] + [[int(c) for c in g] for g in glitch]
                    + [a if k % 2 else b for k in range(39, 50)], dtype=bool)
    assert gait.steady_period(rows) == (39, 2)
    assert gait.steady_period(rows[:43]) == (39, 2)  # two periods after the glitch
    assert gait.steady_period(rows[:42]) is None  # one row less
