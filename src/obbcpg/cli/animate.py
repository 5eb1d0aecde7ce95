"""`obbcpg animate RESULT.csv`: an animation of a hexapod run (GIF; MP4 too where ffmpeg is installed).

Left the body from above (legs, stance feet, support polygon, centre of mass, stability
margin; a MuJoCo body also from the side, with its height, roll and pitch), right the network as in the paper's Fig. 4 (firing neurons black, idle grey, the
shared resources of every edge as the SMER engine holds them). By default the first 2 s
and each transition (1.5 s before to 3.5 s after), a frame every half CPG update, 10 frames
per second: the transitions run of `make run` gives a GIF of about 3 MB (240 frames).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..analysis.replay import default_windows, frame_times, replay
from ..conformance.crosscheck import read_table
from ..cosim.scenario import load_scenario
from ..paths import scenario_folder
from . import build_dir_option, command, output_file, require


def _window(text: str) -> tuple[float, float]:
    try:
        t0, t1 = (float(x) for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--window {text!r}: expected T0:T1 in seconds, e.g. 18:23") from None
    if not t0 < t1:
        raise argparse.ArgumentTypeError(f"--window {text!r}: T0 must be before T1")
    return t0, t1


def animate(result: Path, scenario_path: Path, out: Path, windows=None, frame_step: float | None = None,
            fps: float = 10.0, still: float | None = None) -> list[Path]:
    """Write the animation of `result` (a run of `scenario_path`) to `out` (.gif); return the files."""
    from ..plot.animate import write_animation, write_still

    scenario = load_scenario(scenario_path, build_missing=True)
    table = read_table(result)
    columns = dict(zip(table.names, table.values.T))
    period = float(next(i.start_value(i.variables["update_period"]) for i in scenario.instances.values()
                        if "update_period" in i.variables))
    step = frame_step or period / 2
    if not step > 0:
        raise ValueError(f"--frame-step {step}: must be > 0 s")
    times = [t for t in frame_times(windows or default_windows(scenario), step) if t <= table.time[-1]]
    if not times:
        raise ValueError(f"{result}: no frame in the windows asked for (the result ends at t = {table.time[-1]:g} s)")
    try:
        movie = replay(scenario, table.time, columns, times)
        shown = replay(scenario, table.time, columns, [still]) if still is not None else None
    except ValueError as error:
        raise ValueError(f"{result}: {error}") from None
    written = write_animation(movie, out, fps)
    if shown is not None:
        written.append(write_still(shown, shown.frames[0], out.with_name(f"{out.stem}_still.png")))
    return written


def _command(args: argparse.Namespace) -> int:
    require("plot", "animations")
    scenario = args.scenario or scenario_folder() / f"{args.result.stem}.toml"
    if not scenario.is_file():
        raise ValueError(f"{args.result}: give --scenario (no {scenario} to take it from)")
    out = output_file(args.out, "--out", "the GIF file") or args.result.with_suffix(".gif")
    for path in animate(args.result, scenario, out, args.window, args.frame_step, args.fps, args.still):
        print(f"wrote {path} ({path.stat().st_size} bytes)")
    return 0


def register(subparsers) -> None:
    p = command(subparsers, "animate", __doc__, _command)
    p.add_argument("result", type=Path, metavar="RESULT.csv", help="a result of `obbcpg run`")
    p.add_argument("--scenario", type=Path, help="its scenario (default scenarios/<RESULT name>.toml)")
    p.add_argument("--out", type=Path, help="GIF to write (default RESULT.gif)")
    p.add_argument("--window", type=_window, action="append", metavar="T0:T1",
                   help="time span to animate, s (repeatable; default the start and each transition)")
    p.add_argument("--frame-step", type=float, help="simulated seconds per frame (default half an update)")
    p.add_argument("--fps", type=float, default=10.0, help="frames per second of the GIF (default %(default)s)")
    p.add_argument("--still", type=float, metavar="T", help="also write the frame at T s as <GIF name>_still.png")
    build_dir_option(p)
