"""The picture of `obbcpg walk`: gait diagrams, a hip angle and the body position per gait."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.patches import Patch

from ..analysis.walking import Walk
from ..core.legs import LEGS
from .gait import STANCE_COLOUR, SWING_COLOUR, draw_gait, save_figure, subplots


def plot_walks(walks: list[Walk], path: str | Path, seconds: float = 1.8) -> Path:
    """Gait diagrams (from the foot contacts), the L1 hip angle and the body position of `walks`, as a PNG."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = subplots(len(walks) + 2, 1, figsize=(9, 2.0 * len(walks) + 5.0), sharex=True,
                             gridspec_kw={"height_ratios": [1] * len(walks) + [1.2, 1.6]})
    colours = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, w in zip(axes, walks):
        t = w.trace.time
        shown = int(np.searchsorted(t, t[0] + seconds + 1e-12))
        # Record i + 1 holds the phase latched for the step from t[i] to t[i + 1].
        draw_gait(ax, w.trace.contact[1:shown] < 0.5, LEGS, x0=float(t[0]), dx=float(t[1] - t[0]))
        ax.set_ylabel("leg")
        ax.set_title(f"{w.gait}: duty factor {w.duty_factor():.3f}, mean speed {w.mean_velocity() * 1000:.1f} mm/s "
                     f"({w.update_period:g} s per CPG update)", fontsize=10, loc="left")
    axes[0].legend(handles=[Patch(color=STANCE_COLOUR, label="stance (foot down)"),
                            Patch(color=SWING_COLOUR, label="swing (foot up)")],
                   loc="lower right", bbox_to_anchor=(1.0, 1.15), fontsize=8, ncol=2, frameon=False)
    ax = axes[-2]
    styles = [dict(linewidth=3.0, alpha=0.6), dict(linewidth=1.8, linestyle="--"), dict(linewidth=1.0)]
    for w, colour, style in zip(walks, colours, styles * len(walks)):
        shown = w.trace.time <= w.trace.time[0] + seconds + 1e-12
        ax.plot(w.trace.time[shown], w.trace.angle[shown, 0], color=colour, label=f"{w.gait}: {LEGS[0]}", **style)
    ax.set_ylabel(f"{LEGS[0]} hip angle (rad)\n(+ = forward)")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), fontsize=8, ncol=len(walks), frameon=False)
    ax = axes[-1]
    for w, colour in zip(walks, colours):
        shown = w.trace.time <= w.trace.time[0] + seconds + 1e-12
        ax.plot(w.trace.time[shown], w.trace.body_position[shown] * 1000, color=colour, label=f"{w.gait}: body position")
    ax.set_ylabel("body position (mm)")
    ax.set_xlabel("time (s)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    return save_figure(fig, path)
