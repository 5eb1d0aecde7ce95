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
#: Most work one doStep may do, in both flavours, in units that do not depend on the machine:
#: discrete updates (CPG), internal steps (legs), or physics steps times solver iterations
#: (MuJoCo, whose solver may run every iteration of every physics step). A step that needs
#: more is refused before it starts (at most about a second of work for the Python hexapod
#: CPG or the MuJoCo body at tolerance 0; far less natively).
MAX_WORK_PER_STEP = 10**5


def too_much_work(step: str, needed: float, what: str) -> ValueError:
    """The refusal of a step that needs more than MAX_WORK_PER_STEP units of work:
    "<step> needs <needed> <what>; at most 100000 per step" (`needed` a float, inf past counting)."""
    return ValueError(f"{step} needs {needed:g} {what}; at most {MAX_WORK_PER_STEP} per step")


def last_update_within(elapsed: float, period: float) -> int:
    """Index of the last update at most `elapsed` s after the start: floor(elapsed / period),
    within TIME_TOLERANCE."""
    return math.floor(elapsed / period + TIME_TOLERANCE)
