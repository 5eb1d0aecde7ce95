"""Least stability margin and time unstable per segment (analysis.segments.margin_summary)."""

import numpy as np

from obbcpg.analysis.segments import margin_summary


def test_time_unstable_holds_each_value_until_the_next_row():
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    margin = np.array([0.002, -0.001, -0.003, 0.001, -0.004])
    assert margin_summary(t, margin, 0.0, 2.0) == (-0.003, 1.0)  # rows 0.5 and 1.0, 0.5 s each
    assert margin_summary(t, margin, 1.0, 2.0) == (-0.003, 0.5)
    assert margin_summary(t, margin, 0.0, np.inf) == (-0.004, 1.0)  # the last row lasts no time
