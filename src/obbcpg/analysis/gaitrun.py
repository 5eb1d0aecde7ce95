"""A legged CPG network run from a preset through a transition schedule, with the gait
metrics of each segment (the work of `obbcpg gait`).

A transition `K:F/E` sets every flexor's reversibility to F and every extensor's to E
from update K on (eq. 3 applied to whole groups); `K:group=r[,group=r]` changes only
the groups named.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..core.network import NetworkModel
from ..core.simulate import Trace, simulate
from .gait import Segment, segment_metrics


@dataclass(frozen=True)
class GaitRun:
    """A network run: the trace, the transitions applied, and the metrics of each segment."""

    net: NetworkModel
    preset: str
    trace: Trace
    schedule: tuple[tuple[int, dict[str, int]], ...]
    segments: list[Segment]


def parse_transition(text: str, current: dict[str, int]) -> tuple[int, dict[str, int]]:
    """'60:3/1' (flexor/extensor) or '60:flexor=3' -> (60, group reversibilities from 60 on)."""
    at, sep, spec = text.partition(":")
    try:
        k = int(at)
    except ValueError:
        raise ValueError(f"transition {text!r}: the update {at!r} is not a whole number (write K:F/E)") from None
    if not sep or not spec:
        raise ValueError(f"transition {text!r}: write K:F/E (flexor/extensor) or K:group=r,...")
    new = dict(current)
    if "=" in spec:
        for item in spec.split(","):
            group, _, value = item.partition("=")
            new[group.strip()] = _whole(text, value)
    else:
        f, slash, e = spec.partition("/")
        if not slash:
            raise ValueError(f"transition {text!r}: write K:F/E (flexor/extensor) or K:group=r,...")
        new["flexor"], new["extensor"] = _whole(text, f), _whole(text, e)
    return k, new


def _whole(text: str, value: str) -> object:
    try:
        return int(value)
    except ValueError:
        return value.strip()  # check_reversibility names it


def run_gait(
    net: NetworkModel,
    preset: str,
    transitions: list[str] | tuple[str, ...] = (),
    updates: int = 240,
    exact: bool = False,
) -> GaitRun:
    """Run `net` from `preset` for `updates` updates through the transitions (strings as in
    `parse_transition`) and measure each segment."""
    if updates < 2:
        raise ValueError(f"updates = {updates}: must be at least 2")
    start = net.preset(preset)
    r_now = dict(start.r_by_group)
    schedule = []
    for text in transitions:
        k, r_now = parse_transition(text, r_now)
        if not 1 <= k <= updates:
            raise ValueError(f"transition {text!r}: update {k} outside 1..{updates}")
        if schedule and k <= schedule[-1][0]:
            raise ValueError(f"transition {text!r}: update {k} is not after the previous one ({schedule[-1][0]})")
        net.reversibilities(r_now)  # names the group and value if bad
        schedule.append((k, r_now))
    trace = simulate(
        net.topology, net.reversibilities(start.r_by_group), start.potentials, updates,
        {k: net.reversibilities(r) for k, r in schedule}, exact=exact,
    )
    swing, stance = net.leg_arrays(trace.v)
    labels = [f"{preset} {ratio(start.r_by_group)}"] + [ratio(r) for _, r in schedule]
    segments = segment_metrics(swing, stance, [k for k, _ in schedule], labels, net.legs, net.reference_leg)
    return GaitRun(net, preset, trace, tuple(schedule), segments)


def ratio(r: dict[str, int]) -> str:
    """{flexor: 5, extensor: 1} -> "5/1"; other groups as g=v,..."""
    if set(r) == {"flexor", "extensor"}:
        return f"{r['flexor']}/{r['extensor']}"
    return ",".join(f"{g}={v}" for g, v in r.items())
