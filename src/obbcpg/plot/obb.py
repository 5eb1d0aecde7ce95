"""Pictures of one OBB over time: both outputs and both potentials with their thresholds
(the paper's Fig. 2A and Fig. 3)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from .gait import save_figure, subplots
from ..core.params import EdgeParams
from ..core.simulate import Trace


def plot_obb(trace: Trace, path: Path, title: str, transitions: Sequence[int] = ()) -> Path:
    """Write a 4-panel PNG: v_i, v_j (0/1) and M_i, M_j with the thresholds in force."""
    k = np.arange(len(trace.v))
    params = [EdgeParams.derive(int(ri), int(rj)) for ri, rj in trace.r]
    theta = np.array([[float(p.theta_a), float(p.theta_b)] for p in params])
    fig, axes = subplots(4, 1, figsize=(9, 7), sharex=True, height_ratios=(1, 1, 2, 2))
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


def plot_state_space(runs: Sequence, path: Path, title: str) -> Path:
    """Fig. 2B: each run (analysis.paper.Fig2bRun) in the state space (M_i, M_j, v_j), and beside it
    the clearer projection M_i over the updates, the limit cycle's states marked."""
    fig = Figure(figsize=(12, 5))
    space = fig.add_subplot(1, 2, 1, projection="3d")
    flat = fig.add_subplot(1, 2, 2)
    cycle = sorted(float(m[0]) for m in runs[0].cycle)
    for n, run in enumerate(runs):
        m, vj = run.trace.M[:, 0], run.trace.v[:, 1].astype(float)
        colour = f"C{n}"
        label = f"$M_i(0)$ = {run.start} ({run.transient} update{'' if run.transient == 1 else 's'} to the cycle)"
        space.plot(m[:, 0], m[:, 1], vj, "o-", ms=3, lw=1, color=colour, label=label)
        space.scatter([m[0, 0]], [m[0, 1]], [vj[0]], s=40, marker="s", color=colour)
        flat.plot(np.arange(len(m)), m[:, 0], "o-", ms=3, lw=1, color=colour, label=label)
    for value in cycle:
        flat.axhline(value, color="0.6", lw=0.6, zorder=0)
    theta = float(EdgeParams.derive(*runs[0].trace.r[0]).theta_a)
    flat.axhline(theta, color="0.2", ls="--", lw=1, label=rf"$\theta_i$ = {theta:g}")
    space.set_xlabel("$M_i$")
    space.set_ylabel("$M_j$")
    space.set_zlabel("$v_j$")
    space.set_zticks([0, 1])
    space.view_init(elev=20, azim=-135)
    space.set_title("state space (squares: starts)", fontsize=10)
    flat.set_xlabel("update k")
    flat.set_ylabel("$M_i$ ($M_j = 1 - M_i$)")
    flat.set_title("projection: all runs end on the same 5-state cycle (grey lines)", fontsize=10)
    flat.set_ylim(-0.02, 1.3)
    flat.legend(fontsize=7, loc="upper center", ncol=2)
    flat.grid(alpha=0.3)
    fig.suptitle(title)
    return save_figure(fig, path)
