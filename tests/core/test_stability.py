"""Static stability (obbcpg.core.stability): feet, support polygon, signed margin, the gaits' margins."""

import math

import pytest

from obbcpg.analysis.walking import walk
from obbcpg.core.legs import LEGS, LegModel, load_leg_params
from obbcpg.core.stability import convex_hull, feet, signed_margin, stability_margin
from obbcpg.paths import LEG_PARAMS

PARAMS = load_leg_params(LEG_PARAMS)


def test_feet_lie_leg_length_from_their_hips_outwards():
    positions = feet(PARAMS, LEGS, [0.0, 0.5, -0.5, 0.0, 0.5, -0.5])
    L, y = PARAMS.leg_length, PARAMS.hip_y
    assert positions[0] == (PARAMS.hip_x_front, y + L)
    assert positions[4] == pytest.approx((L * math.sin(0.5), -(y + L * math.cos(0.5))), abs=1e-15)
    assert positions[2] == pytest.approx((PARAMS.hip_x_hind - L * math.sin(0.5), y + L * math.cos(0.5)), abs=1e-15)


def test_margin_is_signed_distance_to_the_support_polygon():
    square = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (0.0, 1.0)]  # a point on an edge is dropped
    assert convex_hull(square) == [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
    assert signed_margin(square, (0.0, 0.0)) == 1.0
    assert signed_margin(square, (0.5, 0.0)) == 0.5
    assert signed_margin(square, (1.0, 0.0)) == 0.0  # on the edge: on the verge of tipping
    assert signed_margin(square, (4.0, 5.0)) == -5.0  # outside: minus the distance to the nearest corner
    assert signed_margin([(0.0, -1.0), (0.0, 1.0)], (3.0, 0.5)) == -3.0  # two feet: the segment
    assert signed_margin([(0.0, -1.0), (0.0, 0.0), (0.0, 1.0)], (0.0, 4.0)) == -3.0  # collinear feet too
    assert signed_margin([(3.0, 4.0)], (0.0, 0.0)) == -5.0  # one foot: the point


def test_standing_body_margin_is_the_half_spread_of_its_feet():
    """All feet down, legs perpendicular: a 32 mm x 36 mm rectangle, centre of mass in its middle."""
    model = LegModel(PARAMS)
    assert model.stability_margin == pytest.approx(PARAMS.hip_x_front, rel=1e-12)
    assert model.outputs()["stability_margin"] == model.stability_margin


def test_tripod_at_the_end_of_stance_against_the_point_line_formula():
    """L1, R2, L3 down at the rear limit: the margin is the distance of the centre of mass to the
    line through the L1 and R2 feet, |a x0 + b y0 + c| / sqrt(a^2 + b^2)."""
    angles, stance = [-0.5] * 6, [True, False, True, False, True, False]
    (x1, y1), (x2, y2) = feet(PARAMS, ["L1", "R2"], [-0.5, -0.5])
    a, b, c = y2 - y1, x1 - x2, x2 * y1 - x1 * y2
    expected = abs(a * PARAMS.com_x + c) / math.sqrt(a * a + b * b)
    assert stability_margin(PARAMS, LEGS, angles, stance) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(0.000724711, abs=1e-9)


def test_no_foot_down_is_unstable_by_the_distance_to_the_nearest_foot():
    margin = stability_margin(PARAMS, LEGS, [0.0] * 6, [False] * 6)
    assert margin == pytest.approx(-math.hypot(PARAMS.hip_x_middle, PARAMS.hip_y + PARAMS.leg_length), rel=1e-12)


def test_gait_margins_rank_wave_tetrapod_tripod_and_the_tripod_stays_up():
    """Mean margin over the steady second half; every gait's minimum is the same front-middle
    diagonal at the rear limit (0.72 mm), positive."""
    margins = {}
    for gait in ("wave", "tetrapod", "tripod"):
        trace = walk(gait, 0.1, 60, PARAMS, comm_step=0.01).trace
        margins[gait] = trace.stability_margin[trace.time >= trace.time[-1] / 2]
    assert margins["wave"].mean() > margins["tetrapod"].mean() > margins["tripod"].mean() > 0.002
    assert min(m.min() for m in margins.values()) == pytest.approx(0.000724711, abs=1e-9)


def test_hips_must_be_ordered_and_the_body_wide():
    with pytest.raises(ValueError, match=r"need hip_x_hind < hip_x_middle < hip_x_front \(m\)"):
        PARAMS.replace(hip_x_front=-0.02)
    with pytest.raises(ValueError, match=r"hip_y = 0.0: a physical parameter must be > 0 \(m\)"):
        PARAMS.replace(hip_y=0.0)
