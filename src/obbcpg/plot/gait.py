"""The gait diagram (docs/network.md, "Insect gaits"): one bar per leg over time, stance filled,
swing left light, updates where both of a leg's neurons are silent marked, transitions drawn."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ..analysis.gait import latch
from ..analysis.gaitrun import ratio
from ..core.files import replace_atomically

STANCE_COLOUR = "#2b2b2b"
SWING_COLOUR = "#f2c14e"
SILENT_COLOUR = "#d1495b"


def save_figure(fig, path: str | Path) -> Path:
    """Lay out and write (PNG, 110 dpi) a figure; create its folder. Returns the path.
    The file is written whole or not at all (see `core.files.replace_atomically`)."""
    fig.tight_layout()
    path = Path(path)
    with replace_atomically(path, "wb") as out:
        fig.savefig(out, dpi=110, format="png")
    return path


def subplots(*grid, figsize=None, dpi=None, **options):
    """(figure, axes) as pyplot's `subplots` makes them, but of a figure outside pyplot: the
    pictures never touch pyplot's figure list nor the user's backend (a notebook's inline
    plots stay as they are). `grid` and `options` go to `Figure.subplots`."""
    fig = Figure(figsize=figsize, dpi=dpi)
    return fig, fig.subplots(*grid, **options)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, length) of each run of True in a 1-D mask."""
    padded = np.concatenate([[False], mask, [False]])
    edges = np.flatnonzero(padded[1:] != padded[:-1])
    return [(int(a), int(b - a)) for a, b in zip(edges[::2], edges[1::2])]


def draw_gait(ax, swing_mask: np.ndarray, legs: Sequence[str], x0: float = 0.0, dx: float = 1.0,
              silent: np.ndarray | None = None) -> None:
    """Draw one bar per leg on `ax`: row k of `swing_mask` (rows x legs, True = swing) covers
    [x0 + k dx, x0 + (k+1) dx); stance filled dark, swing light, `silent` rows marked below."""
    n_legs = len(legs)
    for row, leg in enumerate(legs):
        y = n_legs - 1 - row
        for mask, colour, (y0, height) in ((~swing_mask[:, row], STANCE_COLOUR, (y + 0.15, 0.7)),
                                           (swing_mask[:, row], SWING_COLOUR, (y + 0.15, 0.7))):
            ax.broken_barh([(x0 + a * dx, n * dx) for a, n in _runs(mask)], (y0, height), facecolors=colour)
        if silent is not None:
            ax.broken_barh([(x0 + a * dx, n * dx) for a, n in _runs(silent[:, row])], (y + 0.02, 0.1),
                           facecolors=SILENT_COLOUR)
    ax.set_yticks([n_legs - 1 - i + 0.5 for i in range(n_legs)], legs)
    ax.set_ylim(0, n_legs + 0.6)
    ax.set_xlim(x0, x0 + swing_mask.shape[0] * dx)


def gait_diagram(
    path: str | Path,
    swing: np.ndarray,
    stance: np.ndarray,
    legs: Sequence[str],
    transitions: Sequence[tuple[int, str]] = (),
    title: str = "",
) -> Path:
    """Write the gait diagram of a flexor/extensor trace (updates x legs) as a PNG; return its path.

    `transitions` are (update, label) pairs drawn as dashed lines. Update k is drawn as
    the interval [k, k+1).
    """
    swing, stance = np.asarray(swing).astype(bool), np.asarray(stance).astype(bool)
    latched = latch(swing, stance)
    n_updates, n_legs = latched.shape
    fig, ax = subplots(figsize=(min(4 + n_updates / 12, 16), 1.4 + 0.5 * n_legs), dpi=110)
    draw_gait(ax, latched, legs, silent=~swing & ~stance)
    for k, label in transitions:
        ax.axvline(k, color="#1f5fa8", linestyle="--", linewidth=1.2)
        ax.text(k + 0.5, n_legs + 0.05, f"update {k}: {label}", color="#1f5fa8", fontsize=8, va="bottom")
    ax.set_xlabel("time (CPG updates)")
    ax.set_ylabel("leg")
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(
        handles=[
            Patch(color=STANCE_COLOUR, label="stance (extensor fired last)"),
            Patch(color=SWING_COLOUR, label="swing (flexor fired last)"),
            Patch(color=SILENT_COLOUR, label="both neurons silent"),
        ],
        loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, frameon=False,
    )
    return save_figure(fig, path)


def run_diagram(run, path: str | Path) -> Path:
    """The gait diagram of an `analysis.gaitrun.GaitRun`, transitions marked."""
    swing, stance = run.net.leg_arrays(run.trace.v)
    marks = [(k, f"r = {ratio(r)}") for k, r in run.schedule]
    title = f"{run.net.name}: preset {run.preset} {ratio(run.net.preset(run.preset).r_by_group)}"
    if run.schedule:
        title += " -> " + " -> ".join(ratio(r) for _, r in run.schedule)
    return gait_diagram(path, swing, stance, run.net.legs, marks, title + " (flexor/extensor reversibility)")
