"""The physics picture of `obbcpg run` for a physical body (MujocoHexapod; docs/physics.md).

Top row, one panel per segment (its last 3 s): per leg the CPG's command (thin bar: stance
when the extensor fires) above the ground's contact (thick bar: foot down), so that a
contact lost in stance or a late touchdown shows, with a colour key. Below, on the run's time axis: body
height, roll and pitch, the stability margin from the contact points, and the heading.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ..analysis.physics import plant_of
from ..analysis.segments import SegmentReport, find_signals
from ..cosim.recorder import Result
from .gait import STANCE_COLOUR, SWING_COLOUR, save_figure

WINDOW = 3.0  #: s of each segment shown up close


def _bars(ax, t: np.ndarray, down: np.ndarray, y: float, height: float) -> None:
    """Stance (down) and swing spans of one 0/1 signal as horizontal bars at y."""
    edges = np.flatnonzero(np.diff(down.astype(int))) + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [len(t) - 1]])
    for a, b in zip(starts, ends):
        end = t[b] if b > a else t[a]
        ax.broken_barh([(t[a], end - t[a])], (y, height), color=STANCE_COLOUR if down[a] else SWING_COLOUR)


def plot_physics(result: Result, path: str | Path, reports: list[SegmentReport]) -> Path | None:
    """The picture (module docstring); None when the run has no physical body."""
    body = plant_of(result)
    sig = find_signals(result)
    if body is None or not sig.contact or not reports:
        return None
    t = result.times()
    col = lambda name: result.column(f"{body}.{name}")  # noqa: E731
    fig = Figure(figsize=(12, 8.5), dpi=110)
    grid = fig.add_gridspec(4, len(reports), height_ratios=(2.6, 1.3, 1.1, 1.0))
    for i, seg in enumerate(reports):
        ax = fig.add_subplot(grid[0, i])
        keep = (t >= seg.t1 - WINDOW - 1e-9) & (t <= seg.t1 + 1e-9)
        for n, (leg, contact) in enumerate(zip(sig.legs, sig.contact)):
            y = len(sig.legs) - 1 - n
            _bars(ax, t[keep], result.column(f"{sig.cpg}.extensor_{leg}")[keep] > 0.5, y + 0.62, 0.18)
            _bars(ax, t[keep], result.column(contact)[keep] > 0.5, y + 0.1, 0.45)
        ax.set_yticks([len(sig.legs) - 1 - n + 0.45 for n in range(len(sig.legs))], sig.legs)
        ax.set_ylim(0, len(sig.legs) + 0.8)  # headroom for the colour key
        ax.legend(handles=[Patch(color=STANCE_COLOUR, label="stance: extensor fires / foot down"),
                           Patch(color=SWING_COLOUR, label="swing / foot up")],
                  loc="upper center", ncol=2, fontsize=6.5, frameon=False, borderaxespad=0.1, handlelength=1.2)
        ax.set_xlim(t[keep][0], t[keep][-1])
        ax.set_title(f"{seg.label}: command (thin) over contact (thick)", fontsize=9)
        ax.set_xlabel("time (s)", fontsize=8)
    axes = [fig.add_subplot(grid[row, :]) for row in (1, 2, 3)]
    height, tilt, margin = axes
    height.plot(t, 1000 * col("body_z"), color="k", lw=0.6, label="centre of mass height")
    height.set_ylabel("height (mm)")
    tilt.plot(t, np.degrees(col("roll")), lw=0.6, label="roll")
    tilt.plot(t, np.degrees(col("pitch")), lw=0.6, label="pitch (+ nose down)")
    tilt.set_ylabel("deg")
    margin.plot(t, 1000 * col("stability_margin"), color="tab:green", lw=0.5, label="stability margin")
    margin.axhline(0, color="0.4", lw=0.8)
    margin.set_ylabel("margin (mm)")
    heading = margin.twinx()
    heading.plot(t, np.degrees(np.unwrap(col("yaw"))), color="tab:purple", lw=1.2, label="heading")
    heading.set_ylabel("heading (deg)", color="tab:purple")
    for ax in axes:
        for seg in reports[1:]:
            ax.axvline(seg.t0, color="#1f5fa8", ls="--", lw=1)
        ax.set_xlim(t[0], t[-1])
        ax.legend(fontsize=7, loc="upper left")
    heading.legend(fontsize=7, loc="upper right")
    margin.set_xlabel("time (s)")
    fig.suptitle(f"{result.scenario.name}: what the physical body does (contacts from MuJoCo)", fontsize=10)
    return save_figure(fig, Path(path))
