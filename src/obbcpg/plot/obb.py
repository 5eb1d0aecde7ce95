"""Pictures of one OBB over time: both outputs and both potentials with their thresholds
(the paper's Fig. 2A and Fig. 3)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .gait import save_figure  # noqa: E402
from ..core.params import EdgeParams  # noqa: E402
from ..core.simulate import Trace  # noqa: E402


def plot_obb(trace: Trace, path: Path, title: str, transitions: Sequence[int] = ()) -> Path:
    """Write a 4-panel PNG: v_i, v_j (0/1) and M_i, M_j with the thresholds in force."""
    k = np.arange(len(trace.v))
    params = [EdgeParams.derive(int(ri), int(rj)) for ri, rj in trace.r]
    theta = np.array([[float(p.theta_a), float(p.theta_b)] for p in params])
    fig, axes = plt.subplots(4, 1, figsize=(9, 7), sharex=True, height_ratios=(1, 1, 2, 2))
    for side, name in enumerate("ij"):
        ax = axes[side]
        ax.step(k, trace.v[:, side].astype(int), where="post", color=f"C{side}")
        ax.fill_between(k, trace.v[:, side].astype(int), step="post", alpha=0.3, color=f"C{side}")
        ax.set_ylim(-0.1, 1.2)
        ax.set_yticks([0, 1])
        ax.set_ylabel(f"$v_{name}$")
        ax = axes[2 + side]
        ax.plot(k, trace.M[:, 0, side], "o-", ms=3, color=f"C{side}", label=f"$M_{name}$")
        ax.step(k, theta[:, side], where="post", ls="--", color="0.3", label=rf"$\theta_{name}$ (threshold)")
        ax.set_ylabel(f"$M_{name}$")
        ax.legend(loc="best", fontsize=8)
    for ax in axes:
        for t in transitions:
            ax.axvline(t, color="red", lw=1)
        ax.grid(alpha=0.3)
    if transitions:
        axes[0].text(transitions[0] + 0.2, 1.05, "transition", color="red", fontsize=8, va="bottom")
    axes[-1].set_xlabel("update k (one difference-equation step; duration = update_period)")
    fig.suptitle(title)
    return save_figure(fig, path)
