"""`obbcpg animate RESULT.csv`: an animation of a hexapod run (GIF; MP4 too where ffmpeg is installed).

Left the body from above (legs, stance feet, support polygon, centre of mass, stability
margin; a MuJoCo body also from the side, with its height, roll and pitch), right the
network as in the paper's Fig. 4 (firing neurons black, idle grey, the shared resources of
every edge as the SMER engine holds them). By default the first 2 s and each transition
(1.5 s before to 3.5 s after), a frame every half CPG update, 10 frames per second: the
transitions run of `make run` gives a GIF of about 2 MB (240 frames); a progress bar on a
terminal. `--still T` alone draws and writes only the frame at T s (a PNG).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..conformance.crosscheck import read_table
from ..cosim.scenario import load_scenario
from ..paths import scenario_folder
from . import ProgressBar, build_dir_option, command, output_file, require


def _window(text: str) -> tuple[float, float]:
    try:
        t0, t1 = (float(x) for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--window {text!r}: expected T0:T1 in seconds, e.g. 18:23") from None
    if not t0 < t1:
        raise argparse.ArgumentTypeError(f"--window {text!r}: T0 must be before T1")
    return t0, t1


def _command(args: argparse.Namespace) -> int:
    require("plot", "animations")
    out = output_file(args.out, "--out", "the GIF file") or args.result.with_suffix(".gif")  # the options first
    table = read_table(args.result)
    scenario = args.scenario or scenario_folder() / f"{args.result.stem}.toml"
    if not scenario.is_file():
        raise ValueError(f"{args.result}: give --scenario (no {scenario} to take it from)")
    gif = args.still is None or any(v is not None for v in (args.out, args.window, args.frame_step, args.fps))
    from ..plot.animate import FPS, animate

    bar = ProgressBar(out.name, table.time[-1], table.time[0]) if gif and sys.stderr.isatty() else None
    try:
        written = animate(load_scenario(scenario, build_missing=True), table.time, table.columns(), out,
                          args.window, args.frame_step, FPS if args.fps is None else args.fps, args.still, gif,
                          name=str(args.result), progress=bar)
    finally:
        if bar:
            bar.end()
    for path in written:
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
    p.add_argument("--fps", type=float, help="frames per second of the GIF (default 10)")
    p.add_argument("--still", type=float, metavar="T",
                   help="write the frame at T s (within the run) as <GIF name>_still.png, drawing only that "
                        "frame; the GIF too only when --out, --window, --frame-step or --fps asks for it")
    build_dir_option(p)
