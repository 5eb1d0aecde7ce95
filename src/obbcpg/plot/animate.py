"""The animation of a hexapod run (`obbcpg animate`): the body from above beside the network.

Left: the body seen from above, head up; hips, legs (solid in stance, dashed in swing), the
stance feet as filled dots, the support polygon (green while the centre of mass is inside,
red when not) and the centre of mass, with the stability margin. Right: the network in the
style of the paper's Fig. 4: neurons black while firing, grey when idle; on every edge its
r_a + r_b - 1 shared resources drawn as dots, each next to the neuron holding it as the
SMER engine counts them. A transition can leave an edge's potentials off the SMER lattice
(a fractional count, or one outside 0..r_a + r_b - 1): that edge is drawn red and dotted,
its counts clipped to the range and a fraction shown as a hollow dot.
A physical body (MujocoHexapod) is drawn as recorded, in a frame that follows it (origin
under its centre of mass, x along its heading): from above and from the side, feet in
contact filled and their support polygon, the centre of mass, body height, roll and pitch;
the hips are placed from the centre of mass and the body's orientation (a picture, within
about a mm of the torso's own origin).
Frames come from analysis.replay; `animate` writes a run's animation.
"""

from __future__ import annotations

import math
import shutil
from contextlib import ExitStack, suppress
from dataclasses import replace
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
from matplotlib.animation import FFMpegWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Ellipse, FancyBboxPatch, Polygon
from PIL import Image

from ..analysis.replay import Frame, Replay, default_windows, frame_times
from ..analysis.replay import replay as replay_run
from ..core.files import replace_atomically, temporary_beside
from ..core.legs import LEGS
from ..core.stability import HIP_OF, convex_hull, feet
from ..cosim.system import Scenario

FPS = 10.0  #: frames per second of a GIF, by default (half speed at a frame every half update of 0.1 s)
#: told after each frame drawn: (fraction of the frames done, that frame's time in s)
Progress = Callable[[float, float], None]


def _layout(neurons: Sequence[str]) -> dict[str, tuple[float, float]]:
    """Neuron -> (x, y) in the network picture: flexors inside, extensors outside, legs 1-3 top down."""
    place = {}
    for name in neurons:
        kind, leg = name.split("_", 1)
        side = -1.0 if leg[0] == "L" else 1.0
        place[name] = (side * (1.0 if kind == "F" else 2.2), 1.0 - (int(leg[1]) - 1))
    return place


def _support(ax, points: Sequence[tuple[float, float]], margin: float) -> None:
    """The support polygon of the stance feet `points` (plot coordinates): green while the
    centre of mass is inside (`margin` > 0), red when not; two feet as a red line."""
    if len(points) >= 3:
        ax.add_patch(Polygon(convex_hull(points), closed=True, alpha=0.25,
                             fc="tab:green" if margin > 0 else "tab:red", ec="none"))
    elif len(points) == 2:
        ax.plot(*zip(*points), color="tab:red", lw=3, alpha=0.4)


def _body(ax, replay: Replay, frame: Frame) -> None:
    p = replay.params
    # plot coordinates: X = -y (left of the body on the left), Y = x (head up), in mm
    def to_plot(point):
        return -point[1] * 1000, point[0] * 1000

    ax.add_patch(FancyBboxPatch((-p.hip_y * 1000, (p.hip_x_hind - 0.004) * 1000),
                                                   2 * p.hip_y * 1000, (p.hip_x_front - p.hip_x_hind + 0.008) * 1000,
                                                   boxstyle="round,pad=0,rounding_size=2.5", fc="0.85", ec="0.4"))
    positions = feet(p, LEGS, frame.angles)
    support = [to_plot(f) for f, down in zip(positions, frame.stance) if down]
    _support(ax, support, frame.margin)
    for leg, foot, down in zip(LEGS, positions, frame.stance):
        row, side = HIP_OF[leg]
        hip = to_plot((getattr(p, row), side * p.hip_y))
        tip = to_plot(foot)
        ax.plot([hip[0], tip[0]], [hip[1], tip[1]], color="k" if down else "tab:orange", lw=2,
                ls="-" if down else "--")
        ax.plot(*tip, "o", ms=8, mfc="k" if down else "white", mec="k" if down else "tab:orange", mew=1.5)
        ax.text(tip[0] + (3 if leg[0] == "R" else -3), tip[1], leg, ha="left" if leg[0] == "R" else "right",
                va="center", fontsize=8)
    com = to_plot((p.com_x, 0.0))
    ax.plot(*com, marker="*", ms=13, color="tab:red" if frame.margin < 0 else "tab:blue")
    reach = (p.hip_y + p.leg_length) * 1000 + 8
    ax.set_xlim(-reach, reach)
    ax.set_ylim((p.hip_x_hind - p.leg_length) * 1000 - 4, (p.hip_x_front + p.leg_length) * 1000 + 4)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    swinging = [leg for leg, down in zip(LEGS, frame.stance) if not down]
    ax.set_title(f"body from above (head up)\nswing: {', '.join(swinging) or 'none'};  "
                 f"margin {frame.margin * 1000:+.2f} mm", fontsize=9)


def _network(ax, replay: Replay, frame: Frame) -> None:
    topo = replay.network.topology
    place = _layout(topo.neurons)
    for e, (a, b) in enumerate(topo.edges):
        (xa, ya), (xb, yb) = place[topo.neurons[a]], place[topo.neurons[b]]
        total = frame.reversibilities[a] + frame.reversibilities[b] - 1
        held_a, held_b = frame.held[e]
        on_lattice = held_a.denominator == 1 and 0 <= held_a <= total
        ax.plot([xa, xb], [ya, yb], color="0.75" if on_lattice else "tab:red", lw=1 if on_lattice else 1.5,
                ls="-" if on_lattice else ":", zorder=1)
        held_a, held_b = (min(max(h, 0), total) for h in (held_a, held_b))
        step = 0.7 / max(total, 1)
        dots = [(0.15 + step * j, "tab:blue", "tab:blue") for j in range(math.floor(held_a))]
        dots += [(0.85 - step * j, "tab:blue", "tab:blue") for j in range(math.floor(held_b))]
        if held_a != math.floor(held_a):  # off the SMER lattice: the shared dot, hollow
            dots.append((0.15 + step * math.floor(held_a), "0.3", "white"))
        for f, edge_colour, face in dots:
            ax.plot(xa + f * (xb - xa), ya + f * (yb - ya), "o", ms=5, mfc=face, mec=edge_colour, zorder=2)
    for name, (x, y) in place.items():
        fires = name in frame.firing
        ax.add_patch(Circle((x, y), 0.28, fc="k" if fires else "0.8", ec="k", zorder=3))
        ax.text(x, y, name.replace("_", "\n"), color="white" if fires else "k", ha="center", va="center",
                fontsize=7, zorder=4)
    ax.set_xlim(-2.6, 2.6)
    ax.set_ylim(-1.45, 1.45)
    ax.set_aspect("equal")
    ax.axis("off")
    r = dict(zip(replay.network.topology.neurons, frame.reversibilities))
    ax.set_title(f"network (cf. paper Fig. 4), update {frame.update}: r_flexor = {r['F_L1']}, "
                 f"r_extensor = {r['E_L1']}", fontsize=9)
    ax.text(0, -1.42, "black: firing, grey: idle; dots: each edge's shared resources, beside the neuron\n"
            "holding them (SMER counts); red dotted edge: potentials off the SMER lattice (left by a\n"
            "transition; counts clipped to the edge's range, a fraction hollow)",
            ha="center", va="top", fontsize=7)


def _rotation(roll: float, pitch: float, yaw: float) -> list[list[float]]:
    """Body-to-world rotation of Z-Y-X Euler angles (rad)."""
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), \
        math.sin(yaw)
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


def _physical(top, side, replay: Replay, frame: Frame) -> None:
    """A physical body from above and from the side, in the frame that follows it (mm)."""
    p, pose = replay.params, frame.pose
    cx, cy, cz = pose.com
    cos, sin = math.cos(pose.yaw), math.sin(pose.yaw)

    def local(point):  # world -> (forward, left, up) about the centre of mass's ground point, mm
        dx, dy = point[0] - cx, point[1] - cy
        return (1000 * (dx * cos + dy * sin), 1000 * (-dx * sin + dy * cos), 1000 * point[2])

    turn = _rotation(pose.roll, pose.pitch, 0.0)  # the body's tilt, heading removed
    def hip(leg):  # noqa: E306
        row, s = HIP_OF[leg]
        offset = (getattr(p, row), s * p.hip_y, 0.0)
        return tuple(1000 * sum(turn[i][j] * offset[j] for j in range(3)) + (1000 * cz if i == 2 else 0.0)
                     for i in range(3))

    feet = [local(f) for f in pose.feet]
    hips = [hip(leg) for leg in LEGS]
    down = frame.stance
    support = [(-f[1], f[0]) for f, d in zip(feet, down) if d]
    _support(top, support, frame.margin)
    length = (p.hip_x_front - p.hip_x_hind + 0.006) * 1000
    top.add_patch(Ellipse((0, 0), 12, length, fc="0.85", ec="0.4"))
    side.axhline(0, color="0.5", lw=1)
    side.add_patch(Ellipse((0, 1000 * cz), length, 5, angle=-math.degrees(pose.pitch), fc="0.85", ec="0.4"))
    for leg, h, f, d in zip(LEGS, hips, feet, down):
        style = dict(color="k" if d else "tab:orange", lw=2, ls="-" if d else "--")
        dot = dict(ms=7, mfc="k" if d else "white", mec="k" if d else "tab:orange", mew=1.5)
        top.plot([-h[1], -f[1]], [h[0], f[0]], **style)
        top.plot(-f[1], f[0], "o", **dot)
        top.text(-f[1] + (3 if leg[0] == "R" else -3), f[0], leg, ha="left" if leg[0] == "R" else "right",
                 va="center", fontsize=8)
        if leg[0] == "L":  # the side seen from the left: the left legs in front
            side.plot([h[0], f[0]], [h[2], f[2]], **style)
            side.plot(f[0], f[2], "o", **dot)
    colour = "tab:red" if frame.margin < 0 else "tab:blue"
    top.plot(0, 0, marker="*", ms=13, color=colour)
    side.plot(0, 1000 * cz, marker="*", ms=11, color=colour)
    reach = (p.hip_y + p.leg_length) * 1000 + 8
    top.set_xlim(-reach, reach)
    top.set_ylim((p.hip_x_hind - p.leg_length) * 1000 - 4, (p.hip_x_front + p.leg_length) * 1000 + 4)
    side.set_xlim((p.hip_x_hind - p.leg_length) * 1000 - 4, (p.hip_x_front + p.leg_length) * 1000 + 4)
    side.set_ylim(-1.5, 14)
    for ax in (top, side):
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    swinging = [leg for leg, d in zip(LEGS, down) if not d]
    top.set_title(f"from above (heading up)\nin the air: {', '.join(swinging) or 'none'};  "
                  f"margin {frame.margin * 1000:+.2f} mm", fontsize=9)
    side.set_title(f"left side: height {1000 * cz:.1f} mm, roll {math.degrees(pose.roll):+.1f}, "
                   f"pitch {math.degrees(pose.pitch):+.1f} deg", fontsize=8)


def draw(fig, replay: Replay, frame: Frame) -> None:
    """Draw one frame into `fig` (cleared first)."""
    fig.clear()
    if frame.pose is None:
        body, network = fig.subplots(1, 2, width_ratios=(1, 1.6))
        fig.subplots_adjust(left=0.02, right=0.98, bottom=0.08, top=0.84, wspace=0.05)
        _body(body, replay, frame)
    else:
        grid = fig.add_gridspec(2, 2, width_ratios=(1, 1.6), height_ratios=(2.2, 1.1), left=0.02, right=0.98,
                                bottom=0.04, top=0.86, wspace=0.05, hspace=0.25)
        network = fig.add_subplot(grid[:, 1])
        _physical(fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[1, 0]), replay, frame)
    _network(network, replay, frame)
    text = f"t = {frame.t:.2f} s   segment: {frame.segment}"
    colour = "k"
    if frame.since_transition is not None and frame.since_transition < 2.0:
        text += f"   TRANSITION {frame.since_transition:.2f} s ago"
        colour = "tab:red"
    fig.suptitle(text, color=colour, fontsize=11)


def _figure(physical: bool = False) -> Figure:
    """The figure every frame is drawn into (672 x 336 pixels, a physical body's 672 x 432)."""
    fig = Figure(figsize=(8.4, 5.4 if physical else 4.2), dpi=80)
    FigureCanvasAgg(fig)
    return fig


def write_still(replay: Replay, frame: Frame, path: Path) -> Path:
    """One frame as PNG (written whole or not at all)."""
    fig = _figure(frame.pose is not None)
    draw(fig, replay, frame)
    with replace_atomically(path, "wb") as out:
        fig.savefig(out, format="png")
    return path


def animate(scenario: Scenario, time: np.ndarray, columns: Mapping[str, np.ndarray], out: Path, windows=None,
            frame_step: float | None = None, fps: float = FPS, still: float | None = None, gif: bool = True,
            name: str = "the result", progress: Progress | None = None) -> list[Path]:
    """Write the animation of a run of `scenario` (its recorded `time`, s, and columns by
    `instance.variable`) to `out` (.gif; frames every `frame_step` s, default half a CPG update,
    in `windows`, default analysis.replay.default_windows; `progress` told after each frame),
    with `still` (s, within the run) also the frame at that time as <out name>_still.png;
    with `gif` False only that still is drawn and written. Return the files written.
    ValueErrors (bad input, before anything is drawn) start with `name` or the option at fault."""
    clocked = next((i.update_period for i in scenario.instances.values() if i.update_period is not None), None)
    if clocked is None:
        raise ValueError(f"{scenario.path}: an animation needs a CPG (an instance with an update_period)")
    if still is not None and not time[0] <= still <= time[-1]:
        raise ValueError(f"--still {still:g}: outside the run of {name}, {time[0]:g}..{time[-1]:g} s")
    times = []
    if gif:
        step = frame_step or clocked / 2
        if not step > 0:
            raise ValueError(f"--frame-step {step:g}: must be > 0 s")
        if not fps > 0:
            raise ValueError(f"--fps {fps:g}: must be > 0")
        times = [t for t in frame_times(windows or default_windows(scenario), step) if time[0] <= t <= time[-1]]
        if not times:
            raise ValueError(f"{name}: no frame in the windows asked for (the result holds "
                             f"t = {time[0]:g}..{time[-1]:g} s)")
    try:
        frames = replay_run(scenario, time, columns, times + ([still] if still is not None else []))
    except ValueError as error:
        raise ValueError(f"{name}: {error}") from None
    written = write_animation(replace(frames, frames=frames.frames[:len(times)]), out, fps, progress) if gif else []
    if still is not None:
        written.append(write_still(frames, frames.frames[-1], out.with_name(f"{out.stem}_still.png")))
    return written


def write_animation(replay: Replay, path: Path, fps: float, progress: Progress | None = None) -> list[Path]:
    """The frames as GIF at `path` and, where ffmpeg is installed, as MP4 beside it, each frame
    drawn once, `progress` told after each; each file written to a temporary file renamed
    when complete (none left on an error or Ctrl-C, which raise as they came)."""
    fig = _figure(replay.frames[0].pose is not None)
    targets = [path, path.with_suffix(".mp4")] if shutil.which("ffmpeg") else [path]
    with ExitStack() as files:
        temporary = [files.enter_context(temporary_beside(target)) for target in targets]
        mp4 = None
        if len(temporary) > 1:
            mp4 = FFMpegWriter(fps=fps)
            mp4.setup(fig, temporary[1], dpi=fig.dpi)
        pictures = []
        try:
            for n, frame in enumerate(replay.frames):
                draw(fig, replay, frame)
                fig.canvas.draw()
                pictures.append(Image.frombytes("RGBA", fig.canvas.get_width_height(),
                                                bytes(fig.canvas.buffer_rgba())))
                if mp4 is not None:
                    mp4.grab_frame()
                if progress is not None:
                    progress((n + 1) / len(replay.frames), frame.t)
        except BaseException:
            if mp4 is not None:
                with suppress(Exception):  # ends ffmpeg; its partial file is removed
                    mp4.finish()
            raise
        pictures[0].save(temporary[0], format="GIF", save_all=True, append_images=pictures[1:],
                         duration=int(1000 / fps), loop=0)
        if mp4 is not None:
            mp4.finish()
    return targets
