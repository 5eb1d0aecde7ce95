"""The pictures of `obbcpg run`: the whole run on one time axis, and close-ups of transitions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from ..analysis.gait import latch
from ..analysis.segments import SegmentReport, find_signals, segment_reports
from ..cosim.recorder import Result
from .gait import STANCE_COLOUR, SWING_COLOUR, draw_gait, save_figure, subplots

TRANSITION_COLOUR = "#1f5fa8"

#: Most transitions labelled, and drawn, in the run's picture, and shown up close (the
#: first ones): a schedule that changes every step would otherwise take minutes to draw.
MAX_LABELLED = 12
MAX_DRAWN = 60
MAX_CLOSE_UPS = 4


def plot_result(result: Result, path: str | Path, reports: list[SegmentReport] | None = None) -> Path:
    """One PNG, panels on a shared time axis (s): the gait diagram (from the foot contacts, or
    the CPG outputs) or a lone OBB's outputs and potentials; the body speed; the
    reversibilities in force. Transitions are dashed lines in every panel."""
    sig = find_signals(result)
    t = result.times()
    reports = segment_reports(result) if reports is None else reports
    panels = []
    if sig.legs and (sig.contact or sig.flexor):
        panels.append("gait")
    if sig.neurons:
        panels += ["neurons", "potentials"]
    if sig.velocity:
        panels.append("speed")
    if sig.reversibilities:
        panels.append("r")
    heights = {"gait": 2.4, "neurons": 1.2, "potentials": 2.0, "speed": 1.8, "r": 1.4}
    fig, axes = subplots(len(panels), 1, sharex=True, dpi=110,
                             figsize=(12, 0.9 + sum(heights[p] for p in panels)),
                             gridspec_kw={"height_ratios": [heights[p] for p in panels]}, squeeze=False)
    axes = axes[:, 0]
    dt = float(t[1] - t[0]) if len(t) > 1 else 1.0
    for ax, panel in zip(axes, panels):
        if panel == "gait":
            if sig.contact:
                stance = np.column_stack([result.column(c) for c in sig.contact]).astype(bool)
                swing_mask = ~stance
                what = "foot contacts"
            else:
                swing = np.column_stack([result.column(c) for c in sig.flexor]).astype(bool)
                stance = np.column_stack([result.column(c) for c in sig.extensor]).astype(bool)
                swing_mask = latch(swing, stance)
                what = "CPG outputs"
            draw_gait(ax, swing_mask, sig.legs, x0=float(t[0]), dx=dt)
            ax.set_ylabel("leg")
            ax.set_title(f"gait diagram from the {what}", fontsize=9, loc="left")
            ax.legend(handles=[Patch(color=STANCE_COLOUR, label="stance (foot down)" if sig.contact else "stance"),
                               Patch(color=SWING_COLOUR, label="swing (foot up)" if sig.contact else "swing")],
                      loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, frameon=False)
        elif panel == "neurons":
            v = np.column_stack([result.column(c) for c in sig.neurons]).astype(bool)
            draw_gait(ax, v, ["i", "j"], x0=float(t[0]), dx=dt)
            ax.set_ylabel("neuron")
            ax.set_title("neuron outputs", fontsize=9, loc="left")
            ax.legend(handles=[Patch(color=SWING_COLOUR, label="firing (v = 1)"),
                               Patch(color=STANCE_COLOUR, label="silent (v = 0)")],
                      loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, frameon=False)
        elif panel == "potentials":
            for n, colour in (("i", "#d1495b"), ("j", "#00798c")):
                m, th = f"{sig.cpg}.M_{n}", f"{sig.cpg}.theta_{n}"
                if m in result.names:
                    ax.step(t, result.column(m), where="post", color=colour, label=f"M_{n}")
                if th in result.names:
                    ax.step(t, result.column(th), where="post", color=colour, linestyle=":", label=f"theta_{n}")
            ax.set_ylabel("potential (1)")
            ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, frameon=False)
        elif panel == "speed":
            ax.plot(t, result.column(sig.velocity), color="#555555", linewidth=0.6, label="body velocity")
            means = [(r.mean_speed, r.t0, r.t1) for r in reports if r.mean_speed is not None]
            if means:
                ax.hlines(*zip(*means), color="#d1495b", linewidth=2)
            ax.plot([], [], color="#d1495b", linewidth=2, label="segment mean")
            ax.set_ylabel("speed (m/s)")
            ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, frameon=False)
        elif panel == "r":
            for name in sig.reversibilities:
                ax.step(t, result.column(name), where="post", label=name.split(".", 1)[1])
            ax.set_ylabel("reversibility")
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
            ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, frameon=False)
    schedule = result.scenario.schedule
    if 0 < len(schedule) <= MAX_DRAWN:
        for ax in axes:  # one collection per panel however many transitions
            ax.vlines([c.time for c in schedule], 0, 1, transform=ax.get_xaxis_transform(), color=TRANSITION_COLOUR,
                      linestyle="--", linewidth=1.1 if len(schedule) <= MAX_LABELLED else 0.4)
    if len(schedule) <= MAX_LABELLED:
        for change in schedule:
            axes[0].text(change.time, 1.01, f" {change.label or ''} ({change.time:g} s)", color=TRANSITION_COLOUR,
                         fontsize=8, transform=axes[0].get_xaxis_transform(), va="bottom")
    else:
        drawn = "dashed" if len(schedule) <= MAX_DRAWN else f"more than {MAX_DRAWN}: not drawn"
        axes[0].text(1.0, 1.01, f"{len(schedule)} transitions ({drawn})", color=TRANSITION_COLOUR, fontsize=8,
                     transform=axes[0].transAxes, va="bottom", ha="right")
    axes[-1].set_xlabel("time (s)")
    axes[-1].set_xlim(float(t[0]), float(t[-1]) + dt)
    title = f"{result.scenario.name}: {result.scenario.description}"
    if not result.complete:
        title += f"\nSTOPPED at t = {t[-1]:g} s: {result.error}"
    fig.suptitle(title, fontsize=10)
    return save_figure(fig, path)


#: Seconds shown before and after each transition in the close-up figure.
CLOSE_UP_WINDOW = (1.5, 3.0)


def plot_transitions(result: Result, path: str | Path) -> Path | None:
    """A close-up PNG of each scheduled transition of a walking run (the first MAX_CLOSE_UPS):
    the gait diagram from the foot contacts and the body speed, from 1.5 s before to 3 s
    after. None if nothing to show."""
    sig = find_signals(result)
    changes = [c for c in result.scenario.schedule if c.time > result.times()[0]]
    total, changes = len(changes), changes[:MAX_CLOSE_UPS]
    if not (changes and sig.contact and sig.velocity):
        return None
    t = result.times()
    dt = float(t[1] - t[0])
    stance = np.column_stack([result.column(c) for c in sig.contact]).astype(bool)
    speed = result.column(sig.velocity)
    fig, axes = subplots(2, len(changes), figsize=(4.6 * len(changes) + 1.6, 4.6), dpi=110,
                             sharey="row", squeeze=False, gridspec_kw={"height_ratios": [2.2, 1.2]})
    before, after = CLOSE_UP_WINDOW
    for col, change in enumerate(changes):
        rows = (t >= change.time - before) & (t < change.time + after)
        if not rows.any():
            continue
        first = int(np.argmax(rows))
        gait_ax, speed_ax = axes[0, col], axes[1, col]
        draw_gait(gait_ax, ~stance[rows], sig.legs, x0=float(t[first]), dx=dt)
        gait_ax.set_title(f"{change.label or 'transition'} at {change.time:g} s", fontsize=9)
        speed_ax.plot(t[rows], speed[rows], color="#555555", linewidth=0.8)
        for ax in (gait_ax, speed_ax):
            ax.axvline(change.time, color=TRANSITION_COLOUR, linestyle="--", linewidth=1.1)
            ax.set_xlim(change.time - before, change.time + after)
        speed_ax.set_xlabel("time (s)")
    axes[0, 0].set_ylabel("leg")
    axes[1, 0].set_ylabel("speed (m/s)")
    axes[0, -1].legend(handles=[Patch(color=STANCE_COLOUR, label="stance (foot down)"),
                                Patch(color=SWING_COLOUR, label="swing (foot up)")],
                       loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    shown = "" if total == len(changes) else f" (the first {len(changes)} of {total})"
    fig.suptitle(f"{result.scenario.name}: the transitions up close{shown} (dashed: the command)", fontsize=10)
    return save_figure(fig, path)
