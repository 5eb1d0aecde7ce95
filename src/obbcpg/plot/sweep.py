"""The pictures of `obbcpg sweep`, from the rows of a results file ({column: text}).

- gait_map: mean body speed (colour) over two swept axes, the gait named in each cell,
  one panel per value of a third axis, in the sweep file's order;
- outcomes: per value of one axis (in the sweep file's order), the share of runs reaching each gait or deadlocking,
  and a histogram of the convergence times (updates);
- physics_map: a physical body's mean speed (the gait named), cost of transport, least
  stability margin and falls over two swept axes, one panel each.
All show segment s0 (the runs' first segment).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import matplotlib
import numpy as np

from .gait import save_figure, subplots


def _value(text: str):
    try:
        number = float(text)
    except ValueError:
        return text
    return int(number) if number == int(number) and "." not in text else number


def _sorted_values(rows, column: str) -> list:
    return sorted({_value(row[column]) for row in rows}, key=lambda v: (isinstance(v, str), v))


def _file_order(rows, column: str) -> list:
    """A swept axis's values in the sweep file's order (the order of the runs' numbers)."""
    ordered = sorted(rows, key=lambda row: int(row["run"]))
    return list(dict.fromkeys(_value(row[column]) for row in ordered))


def plot_sweep(rows: list[dict[str, str]], plot: dict, path: str | Path, title: str = "") -> Path:
    """Draw the [plot] of a sweep file (kind gait_map or outcomes) from its rows, as a PNG."""
    if plot["kind"] == "gait_map":
        return plot_gait_map(rows, plot["x"], plot["y"], plot.get("panels"), path, title)
    if plot["kind"] == "physics_map":
        return plot_physics_map(rows, plot["x"], plot["y"], path, title)
    return plot_outcomes(rows, plot["by"], path, title)


def plot_gait_map(rows, x: str, y: str, panels: str | None, path, title: str = "") -> Path:
    """Mean speed (m/s, colour) over x and y, the gait (and duty factor) written in each cell."""
    groups = _file_order(rows, panels) if panels else [None]
    xs, ys = _sorted_values(rows, x), _sorted_values(rows, y)
    speeds = [float(r["s0.mean_speed"]) for r in rows if r["status"] == "ok" and r["s0.mean_speed"]]
    top = max(speeds, default=1.0)
    columns = min(2, len(groups))
    lines = -(-len(groups) // columns)
    # a panel at least 3 in wide: with few x values its colour bar and the title still fit
    fig, axes = subplots(lines, columns, figsize=(2.0 + max(0.75 * len(xs), 3.0) * columns,
                                                  0.8 + (0.9 + 0.5 * len(ys)) * lines), squeeze=False)
    for ax, group in zip(axes.ravel(), groups):
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            if panels and _value(r[panels]) != group:
                continue
            i, j = ys.index(_value(r[y])), xs.index(_value(r[x]))
            if r["status"] != "ok":
                label = "failed"
            else:
                grid[i, j] = float(r["s0.mean_speed"]) if r["s0.mean_speed"] else np.nan
                name = _gait_lines(r["s0.gait"])
                label = name + (("\n" if name == r["s0.gait"] else " ") + r["s0.duty"]
                                if r["s0.duty"] and r["s0.gait"] != "deadlock" else "")
            ax.text(j, i, label, ha="center", va="center", fontsize=6.5)
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", vmin=0.0, vmax=top, alpha=0.85)
        ax.set_xticks(range(len(xs)), [f"{v:g}" if not isinstance(v, str) else v for v in xs], fontsize=8)
        ax.set_yticks(range(len(ys)), [str(v) for v in ys], fontsize=8)
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(f"{panels} = {group}" if panels else "", fontsize=10)
        fig.colorbar(image, ax=ax, label="mean speed (m/s)")
    for ax in axes.ravel()[len(groups):]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=10)
    return save_figure(fig, Path(path))


def _gait_lines(name: str) -> str:
    """A gait's name for a map's cell: "tripod groups" on two lines."""
    return name.replace(" groups", "\ngroups")


def _number(text: str) -> float:
    return float(text) if text not in ("", None) else np.nan


def plot_physics_map(rows, x: str, y: str, path, title: str = "") -> Path:
    """Four maps over x and y of a physical body's runs: speed (gait named), cost of transport,
    least stability margin (mm) and the time of a fall."""
    xs, ys = _sorted_values(rows, x), _sorted_values(rows, y)
    panels = [("s0.mean_speed", "mean speed (m/s)", "viridis", 1.0, "{:.3f}"),
              ("s0.cost_of_transport", "cost of transport", "magma_r", 1.0, "{:.1f}"),
              ("s0.min_margin", "least stability margin (mm)", "RdYlGn", 1000.0, "{:.0f}"),
              ("s0.fell_at", "fell at (s); blank: never", "Reds_r", 1.0, "{:.1f}")]
    fig, axes = subplots(2, 2, figsize=(2.6 + max(1.3 * len(xs), 5.0), 1.6 + 0.9 * len(ys)), squeeze=False)
    for ax, (column, label, cmap, scale, fmt) in zip(axes.ravel(), panels):
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            i, j = ys.index(_value(r[y])), xs.index(_value(r[x]))
            if r["status"] != "ok":
                ax.text(j, i, "failed", ha="center", va="center", fontsize=6.5)
                continue
            grid[i, j] = _number(r[column]) * scale
            text = ("never" if column == "s0.fell_at" else "") if np.isnan(grid[i, j]) else fmt.format(grid[i, j])
            if column == "s0.mean_speed":
                text = f"{_gait_lines(r['s0.gait'])}\n{text}"
            ax.text(j, i, text, ha="center", va="center", fontsize=6.5)
        finite = grid[np.isfinite(grid)]
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap=cmap, alpha=0.85,
                          vmin=finite.min() if finite.size else 0, vmax=finite.max() if finite.size else 1)
        ax.set_xticks(range(len(xs)), [f"{v:g}" if not isinstance(v, str) else v for v in xs], fontsize=8)
        ax.set_yticks(range(len(ys)), [str(v) for v in ys], fontsize=8)
        ax.set_xlabel(x, fontsize=8)
        ax.set_ylabel(y, fontsize=8)
        if finite.size:
            fig.colorbar(image, ax=ax)
        else:  # nothing to scale: no colour bar, the panel says so
            label = label.split(";")[0] + (": no run fell" if column == "s0.fell_at" else ": none measured")
        ax.set_title(label, fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, Path(path))


def plot_outcomes(rows, by: str, path, title: str = "") -> Path:
    """Share of runs per outcome (gait reached, deadlock, ...) and convergence histograms, per value of `by`."""
    values = _file_order(rows, by)
    outcomes = Counter(r["s0.gait"] if r["status"] == "ok" else "failed" for r in rows)
    order = [name for name, _ in outcomes.most_common()]
    colours = dict(zip(order, matplotlib.colormaps["tab10"].colors * 3))
    colours["deadlock"] = "black"
    fig, (left, right) = subplots(1, 2, figsize=(12, 4.6))
    labelled = set()
    for i, value in enumerate(values):
        mine = [r for r in rows if _value(r[by]) == value]
        counts = Counter(r["s0.gait"] if r["status"] == "ok" else "failed" for r in mine)
        bottom = 0.0
        for name in order:
            share = counts[name] / len(mine)
            if share:
                left.bar(i, share, bottom=bottom, color=colours[name], edgecolor="white",
                         label=None if name in labelled else name)
                labelled.add(name)
                if share > 0.04:
                    left.text(i, bottom + share / 2, f"{name} {100 * share:.1f}%", ha="center", va="center",
                              fontsize=7, color="white" if name == "deadlock" else "black")
                bottom += share
        times = [int(r["s0.convergence"]) for r in mine if r["s0.convergence"] and r["s0.gait"] != "deadlock"]
        if times:
            right.hist(times, bins=range(0, max(times) + 2), alpha=0.6, label=f"{by} = {value} ({len(times)} runs)")
    left.set_xticks(range(len(values)), [f"{by} = {v}" for v in values])
    left.set_ylabel(f"share of {len(rows) // max(1, len(values))} runs")
    left.set_ylim(0, 1)
    left.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    right.set_xlabel("updates until the outputs repeat (runs without deadlock)")
    right.set_ylabel("runs")
    right.legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    return save_figure(fig, Path(path))

