"""One OBB against the paper's Tables 1-2 and Figs. 2A and 3 (docs/model.md)."""

from fractions import Fraction as F

import numpy as np
import pytest

from obbcpg.core.params import EdgeParams, r_prime
from obbcpg.core.simulate import DeadlockError, simulate
from obbcpg.core.exact import ExactCpg
from obbcpg.core.fast import FastCpg
from obbcpg.core.topology import OBB, Topology


def test_table1_weights_and_thresholds():
    p = EdgeParams.derive(3, 12)
    assert (p.r_prime, p.f) == (100, 12)
    assert (p.w_ab, p.w_ba) == (F("0.03"), F("0.12"))
    assert (p.theta_a, p.theta_b) == (F("0.25"), F("0.75"))


def test_table2_weights_and_thresholds():
    p = EdgeParams.derive(3, 3)
    assert (p.r_prime, p.f) == (10, 3)
    assert (p.w_ab, p.w_ba) == (F("0.3"), F("0.3"))
    assert (p.theta_a, p.theta_b) == (1, 0)


def test_h_of_the_papers_example_is_1000():
    assert r_prime(77, 463) == 1000
    assert EdgeParams.derive(77, 463).f == 539


def test_fig2a_steady_period_duty_and_state_at_update_14():
    t = simulate(OBB, (3, 12), [("0.66", "0.34")], 60, exact=True)
    i, j = t.firing("i"), t.firing("j")
    assert i[:14].all() and not j[:14].any()  # i fires at updates 0..13
    assert t.exact_M[14][0] == (F("0.24"), F("0.76"))  # Table 2's initial value
    pattern = [1, 1, 1, 1, 0]  # from update 15: i, i, i, i, j repeating
    assert i[15:60].tolist() == (pattern * 9)[:45]
    assert (j[14:] == ~i[14:]).all()
    assert i[20:60].mean() == 0.8


def test_fig3_transition_at_update_14_update_by_update():
    t = simulate(OBB, (3, 12), [("0.66", "0.34")], 30, {14: (3, 3)}, exact=True)
    # New thresholds (1, 0) decide v(14); the new weights 0.3 act from update 15 on.
    assert t.exact_M[14][0] == (F("0.24"), F("0.76"))
    assert t.exact_M[15][0] == (F("0.54"), F("0.46"))
    assert t.exact_M[16][0] == (F("0.84"), F("0.16"))
    assert t.exact_M[17][0] == (F("1.14"), F("-0.14"))
    assert t.firing("i")[14:24].tolist() == [0, 0, 0, 1, 0, 1, 0, 1, 0, 1]  # 3 updates silent
    assert t.firing("j")[14:24].tolist() == [1, 1, 1, 0, 1, 0, 1, 0, 1, 0]
    assert t.r[13].tolist() == [3, 12] and t.r[14].tolist() == [3, 3]
    assert t.firing("i")[17:].mean() == pytest.approx(0.5, abs=1 / 13)


def test_potential_sum_is_conserved_exactly_and_in_floats():
    exact = simulate(OBB, (7, 9), [("0.41", "0.59")], 500, exact=True)
    assert all(sum(pair[0]) == 1 for pair in exact.exact_M)
    fast = simulate(OBB, (7, 9), [(0.41, 0.59)], 500)
    assert np.abs(fast.M.sum(axis=2) - 1).max() < 1e-9


def test_fast_matches_exact_for_a_million_updates_of_table1():
    n = 1_000_000
    exact = simulate(OBB, (3, 12), [("0.66", "0.34")], n, exact=True)
    fast = simulate(OBB, (3, 12), [(0.66, 0.34)], n)
    assert np.array_equal(exact.v, fast.v)
    assert np.abs(fast.M.sum(axis=2) - 1).max() < 1e-9


def test_fast_matches_exact_on_1000_random_configurations():
    """1,000 random OBBs (r in 1..50, decimal starts summing to 1), run side by side as one
    network of disjoint edges (a degree-1 neuron is a plain OBB neuron), 3,000 updates."""
    rng = np.random.default_rng(20261213)
    count, updates = 1000, 3000
    r = [int(x) for x in rng.integers(1, 51, size=2 * count)]
    m_i = rng.integers(0, 101, size=count) / 100
    starts = [(float(x), round(1 - float(x), 2)) for x in m_i]
    union = Topology(tuple(f"n{n}" for n in range(2 * count)), tuple((2 * e, 2 * e + 1) for e in range(count)))
    exact = ExactCpg(union, r, starts)
    fast = FastCpg(union, r, starts)
    assert np.array_equal(exact.v, fast.v)
    for k in range(updates):
        exact.step()
        fast.step()
        assert np.array_equal(exact.v, fast.v), f"update {k + 1}: firing differs"
    assert np.abs(fast.M.sum(axis=1) - 1).max() < 1e-9
    # Pairs that fell silent are stuck exactly on both thresholds (M + theta sums are both 1).
    for e in np.flatnonzero(~(fast.v[0::2] | fast.v[1::2])):
        assert tuple(exact.M[e]) == (exact.params[e].theta_a, exact.params[e].theta_b)


def test_both_neurons_on_threshold_is_reported_as_deadlock():
    with pytest.raises(DeadlockError, match="deadlock at update 0"):
        simulate(OBB, (3, 3), [(1, 0)], 10, exact=True)
    with pytest.raises(DeadlockError, match="deadlock at update 0"):
        simulate(OBB, (3, 3), [(1.0, 0.0)], 10)


def test_start_values_not_summing_to_one_warn_but_run():
    with pytest.warns(UserWarning, match="sum to 0.9, not 1: dead zone"):
        simulate(OBB, (3, 12), [(0.6, 0.3)], 5, exact=True)
    with pytest.warns(UserWarning, match="sum to 1.1, not 1: co-firing"):
        simulate(OBB, (3, 12), [(0.7, 0.4)], 5)


@pytest.mark.parametrize(
    "r, start, message",
    [
        ((0, 12), (0.66, 0.34), r"r_i = 0: a reversibility must be >= 1"),
        ((3, -2), (0.66, 0.34), r"r_j = -2: a reversibility must be >= 1"),
        ((3.5, 12), (0.66, 0.34), r"r_i = 3.5: a reversibility must be a whole number"),
        ((3, 12), (float("nan"), 0.34), r"M_i_start = nan: must be a finite number"),
        ((3, 12), (0.66, float("inf")), r"M_j_start = inf: must be a finite number"),
    ],
)
@pytest.mark.parametrize("exact", [True, False])
def test_bad_input_is_a_one_line_value_error(r, start, message, exact):
    with pytest.raises(ValueError, match=message) as info:
        simulate(OBB, r, [start], 5, exact=exact)
    assert "\n" not in str(info.value)


def test_bad_update_period_names_it():
    from obbcpg.core.params import check_update_period

    for bad in (0, -1.0, float("nan"), float("inf"), "fast"):
        with pytest.raises(ValueError, match=r"update_period = .*: must be"):
            check_update_period(bad)
    assert check_update_period(0.1) == 0.1
