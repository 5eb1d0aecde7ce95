"""Gait metrics from flexor/extensor outputs (docs/network.md, "Insect gaits"; paper Section III.C).

Works on any trace, whoever produced it (the network core, an FMU, a recorded CSV):
`swing` and `stance` are arrays of shape (updates, legs) holding the flexor and the
extensor output of each leg, 0/1 (bool or 0.0/1.0). A leg is latched: it is in swing
from an update where its flexor fires until one where its extensor fires, and in
stance the other way round; before either has fired it counts as in stance.

All times are in updates; duty factors and phases are exact fractions of the period.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Sequence

import numpy as np


def latch(swing: np.ndarray, stance: np.ndarray) -> np.ndarray:
    """True where a leg is in swing: its flexor fired more recently than its extensor.
    An update where both fire counts as swing; before any firing, a leg is in stance."""
    swing, stance = _as_bool(swing, "swing"), _as_bool(stance, "stance")
    if swing.shape != stance.shape:
        raise ValueError(f"swing has shape {swing.shape}, stance {stance.shape}: they must match")
    out = np.zeros(swing.shape, dtype=bool)
    state = np.zeros(swing.shape[1], dtype=bool)
    for k in range(swing.shape[0]):
        state = np.where(swing[k], True, np.where(stance[k], False, state))
        out[k] = state
    return out


def _as_bool(values, name: str) -> np.ndarray:
    array = np.asarray(values)
    if array.ndim != 2:
        raise ValueError(f"{name}: expected an array of shape (updates, legs), got shape {array.shape}")
    if not np.isin(array, (0, 1)).all():
        bad = array[~np.isin(array, (0, 1))].flat[0].item()
        raise ValueError(f"{name}: outputs must be 0 or 1, found {bad!r}")
    return array.astype(bool)


def steady_period(rows: np.ndarray) -> tuple[int, int] | None:
    """(start, period) of the repetition of the rows' end that no other lag outdoes; None if it
    does not span two full periods.

    For a lag P, the tail is the longest run of last rows with rows[k] == rows[k - P]
    inside it after its first P, and its verified part V_P is the tail minus those first P
    rows (every P has a tail of at least P rows trivially: nothing is compared there). The
    lags are scanned upwards; a lag Q replaces the lag P held when it is verified at least as
    long (V_Q >= V_P), unless Q is a multiple of P whose verified rows lie in P's tail (then
    P explains them: a steady gait after a glitch matches itself at lags across the glitch).
    The lag held at the end is the period when it is verified over a whole period (V_P >= P:
    two full periods), and its tail starts at `start`. Why (docs/network.md, "Gait metrics"):
    if the last 2T rows repeat with the true period T, T is verified over at least T rows; a
    shorter lag P that is no divisor of T over at most T - 2 (two periods P and T over
    T + P - 1 rows would make gcd(P, T) a period: Fine and Wilf), a divisor's tail is at most
    T - 1 rows, a multiple kT is verified over fewer rows than T is unless it reaches beyond
    T's tail. So a run of equal rows inside the cycle (every foot down, every extensor firing)
    never passes for period 1, whatever row the segment ends on, a deadlock (the same row to
    the end) is period 1, and a long convergence costs nothing as long as two periods follow.
    With fewer than two true periods at the end the answer is None unless a shorter repetition
    outdoes the part of the true cycle seen (the rows cannot tell it from a deadlock begun there)."""
    n = len(rows)
    flat = rows.reshape(n, -1) if n else rows
    held = (-1, 0, 0)  # (verified rows, lag, start)
    lag = 1
    while lag < n and n - lag >= held[0]:  # a lag's verified part is at most n - lag rows
        differ = np.flatnonzero((flat[:-lag] != flat[lag:]).any(axis=1))
        start = int(differ[-1]) + 1 if len(differ) else 0
        verified, (best, period, _) = n - lag - start, held
        explained = period and lag % period == 0 and verified <= best + period
        if verified >= best and not explained:
            held = (verified, lag, start)
        lag += 1
    verified, period, start = held
    return (start, period) if period and verified >= period else None


def silent_updates(swing: np.ndarray, stance: np.ndarray) -> np.ndarray:
    """Per leg, the updates of a flexor/extensor trace (bool, updates x legs) where both are silent."""
    return (~swing & ~stance).sum(axis=0)


@dataclass(frozen=True)
class GaitMetrics:
    """Gait measures over one stretch of updates [start, stop) of a trace.

    The steady measures (period onwards) come from the periodic part of the stretch and
    are None when the stretch has not settled into a period repeated at least twice.
    """

    legs: tuple[str, ...]
    start: int  #: first update of the stretch
    stop: int  #: one past its last update
    convergence: int | None  #: updates from `start` until the outputs repeat with `period`
    period: int | None  #: updates per gait cycle
    duty: dict[str, Fraction] | None  #: fraction of the cycle each leg is in (latched) stance
    onsets: dict[str, tuple[int, ...]] | None  #: swing onsets in the first steady cycle, updates
    phase: dict[str, Fraction] | None  #: first swing onset relative to the reference leg's, in cycles
    phase_lag: np.ndarray | None  #: phi[a, b] = ((t_on_b - t_on_a) / T) mod 1, Fractions
    swing_groups: tuple[tuple[str, ...], ...] | None  #: legs whose swings start together, in onset order from
    #: the reference leg's group (the first onset's when the reference leg does not swing)
    swing_counts: tuple[int, ...] | None  #: legs in swing at each update of one cycle
    min_stance: int | None  #: least number of legs in stance during the steady cycle
    min_stance_all: int  #: least number of legs in stance over the whole stretch
    silent: dict[str, int]  #: per leg, updates in the stretch where flexor and extensor are both silent
    cofiring: dict[str, int]  #: per leg, updates where both fire (should be none)

    @property
    def settled(self) -> bool:
        return self.period is not None


def gait_metrics(
    swing: np.ndarray,
    stance: np.ndarray,
    legs: Sequence[str] | None = None,
    start: int = 0,
    stop: int | None = None,
    reference: str | None = None,
) -> GaitMetrics:
    """Measure the gait in updates [start, stop) of a flexor (`swing`) / extensor (`stance`) trace.

    Latching uses the whole trace up to `stop`, so a stretch that starts mid-swing is read
    right. `reference` is the leg whose swing onset is phase 0 (default: the first leg).
    The steady measures are those of the period `steady_period` finds in the stretch's rows.
    """
    swing, stance = _as_bool(swing, "swing"), _as_bool(stance, "stance")
    n_updates, n_legs = swing.shape
    legs = tuple(legs) if legs is not None else tuple(f"leg{i}" for i in range(n_legs))
    if len(legs) != n_legs:
        raise ValueError(f"legs: {len(legs)} names for {n_legs} columns")
    stop = n_updates if stop is None else stop
    if not 0 <= start < stop <= n_updates:
        raise ValueError(f"stretch [{start}, {stop}): must lie within the {n_updates} updates of the trace")
    reference = legs[0] if reference is None else reference
    if reference not in legs:
        raise ValueError(f"reference = {reference!r}: not one of the legs {', '.join(legs)}")
    latched = latch(swing[:stop], stance[:stop])[start:]
    sw, st = swing[start:stop], stance[start:stop]
    silent = {leg: int(n) for leg, n in zip(legs, silent_updates(sw, st))}
    cofiring = {leg: int(n) for leg, n in zip(legs, (sw & st).sum(axis=0))}
    min_stance_all = int((~latched).sum(axis=1).min())
    found = steady_period(np.concatenate([sw, st], axis=1))
    empty = dict(convergence=None, period=None, duty=None, onsets=None, phase=None, phase_lag=None,
                 swing_groups=None, swing_counts=None, min_stance=None)
    if found is None:
        return GaitMetrics(legs, start, stop, min_stance_all=min_stance_all, silent=silent, cofiring=cofiring, **empty)
    first, period = found
    # The second steady cycle: by then every latch was set inside the periodic part.
    cycle = latched[first + period: first + 2 * period]
    before = np.roll(cycle, 1, axis=0)
    rising = cycle & ~before
    onsets = {leg: tuple(int(k) for k in np.flatnonzero(rising[:, i])) for i, leg in enumerate(legs)}
    duty = {leg: Fraction(int((~cycle[:, i]).sum()), period) for i, leg in enumerate(legs)}
    counts = tuple(int(c) for c in cycle.sum(axis=1))
    t_on = {leg: (on[0] if on else None) for leg, on in onsets.items()}
    phase_lag = np.empty((n_legs, n_legs), dtype=object)
    for i, a in enumerate(legs):
        for j, b in enumerate(legs):
            phase_lag[i, j] = (None if t_on[a] is None or t_on[b] is None
                               else Fraction((t_on[b] - t_on[a]) % period, period))
    ref = legs.index(reference)
    phase = {leg: phase_lag[ref, j] for j, leg in enumerate(legs)}
    groups: dict[int, list[str]] = {}
    for leg in legs:
        for k in onsets[leg]:
            groups.setdefault(k, []).append(leg)
    swing_groups = tuple(tuple(groups[k]) for k in sorted(groups))
    lead = next((i for i, g in enumerate(swing_groups) if reference in g), 0)
    swing_groups = swing_groups[lead:] + swing_groups[:lead]
    return GaitMetrics(
        legs, start, stop,
        convergence=first, period=period, duty=duty, onsets=onsets, phase=phase, phase_lag=phase_lag,
        swing_groups=swing_groups, swing_counts=counts, min_stance=n_legs - max(counts),
        min_stance_all=min_stance_all, silent=silent, cofiring=cofiring,
    )


@dataclass(frozen=True)
class Segment:
    """One stretch of a run between transitions: the reversibilities in force and its metrics."""

    label: str
    metrics: GaitMetrics


def segment_metrics(
    swing: np.ndarray,
    stance: np.ndarray,
    boundaries: Sequence[int],
    labels: Sequence[str] | None = None,
    legs: Sequence[str] | None = None,
    reference: str | None = None,
) -> list[Segment]:
    """Metrics per segment of a trace cut at the transition updates `boundaries`
    (segment i runs from boundary i-1, or 0, to boundary i, or the end)."""
    n = np.asarray(swing).shape[0]
    cuts = [0, *boundaries, n]
    if any(b <= a for a, b in zip(cuts, cuts[1:])):
        raise ValueError(f"transition updates {list(boundaries)}: must increase strictly within 1..{n - 1}")
    labels = list(labels) if labels is not None else [f"segment {i}" for i in range(len(cuts) - 1)]
    if len(labels) != len(cuts) - 1:
        raise ValueError(f"labels: {len(labels)} given for {len(cuts) - 1} segments")
    return [
        Segment(label, gait_metrics(swing, stance, legs, start=a, stop=b, reference=reference))
        for label, a, b in zip(labels, cuts, cuts[1:])
    ]


def duty_text(m: GaitMetrics) -> str:
    """A settled gait's duty factor: '5/6', or 'least..most' when the legs' differ."""
    duties = sorted(set(m.duty.values()))
    return str(duties[0]) if len(duties) == 1 else f"{duties[0]}..{duties[-1]}"


def groups_text(groups: Sequence[Sequence[str]]) -> str:
    """Swing groups (or any legs per update) as '{L1,L3,R2} {L2,R1,R3}'."""
    return " ".join("{" + ",".join(g) + "}" for g in groups)


def fraction_text(x: Fraction | None) -> str:
    """'5/6', '1', '0' or '-' for None."""
    return "-" if x is None else str(x)


def format_table(segments: Sequence[Segment]) -> str:
    """A plain-text table: one block per segment, one row per leg, then the segment's summary.
    A segment's updates are given first..last, both included, and counted."""
    lines = []
    for seg in segments:
        m = seg.metrics
        lines.append(f"{seg.label}  (updates {m.start}..{m.stop - 1}: {m.stop - m.start})")
        if m.settled:
            lines.append(f"  converged after {m.convergence} updates; period {m.period} updates; "
                         f"least legs in stance {m.min_stance} (whole segment {m.min_stance_all})")
            lines.append(f"  swing groups in onset order: {groups_text(m.swing_groups)}")
        else:
            lines.append(f"  not periodic within the segment (no period repeated twice); "
                         f"least legs in stance {m.min_stance_all}")
        lines.append(f"  {'leg':<4} {'duty':>6} {'phase':>6} {'silent':>7}")
        for leg in m.legs:
            duty = fraction_text(m.duty[leg]) if m.settled else "-"
            phase = fraction_text(m.phase[leg]) if m.settled else "-"
            lines.append(f"  {leg:<4} {duty:>6} {phase:>6} {m.silent[leg]:>7}")
    return "\n".join(lines)
