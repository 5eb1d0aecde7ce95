"""When discrete CPG updates happen: the timing rule every flavour and every master shares.

Update k (k = 1, 2, ...) happens at t_k = t_start + k * update_period (s), t_start being
the experiment's start time. A communication step (t, t + h] performs every update with
t < t_k <= t + h; "<=" is taken within a relative TIME_TOLERANCE of the period, so that
0.1 * 3 counts as the third update of a 0.1 s period. An input set at a communication
point is in force for the updates after that point.
"""

from __future__ import annotations

import math

#: Relative tolerance (of the update period) on update instants; also of a communication
#: point against the instance's time (of max(|time|, h)).
TIME_TOLERANCE = 1e-9
#: Most discrete updates (CPG) or internal steps (legs) one doStep may make, in both
#: flavours: a step that needs more is refused before it starts (about a second of work
#: for the Python hexapod CPG; far less natively).
MAX_WORK_PER_STEP = 10**5


def last_update_within(elapsed: float, period: float) -> int:
    """Index of the last update at most `elapsed` s after the start: floor(elapsed / period),
    within TIME_TOLERANCE."""
    return math.floor(elapsed / period + TIME_TOLERANCE)
