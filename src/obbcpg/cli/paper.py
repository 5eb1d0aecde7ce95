"""`obbcpg paper`: every number the paper states beside the model's, and its figures."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..analysis.paper import (DISCREPANCY, TRANSITION_UPDATE, fig2a_trace, fig2b_runs, fig3_trace, format_fig2b,
                              format_table, rows)
from . import command, output_folder, require


def run(args: argparse.Namespace) -> int:
    require("plot", "the figures")
    out = output_folder(Path(args.out), "--out")
    from ..plot.obb import plot_obb, plot_state_space

    table = rows()
    print(format_table(table))
    print()
    print("Note. " + DISCREPANCY)
    print()
    runs = fig2b_runs()
    print(format_fig2b(runs))
    print()
    pictures = [
        plot_obb(fig2a_trace(), out / "fig2a_obb.png",
                 "OBB of Table 1: r = (3, 12), M(0) = (0.66, 0.34) -- cf. paper Fig. 2A"),
        plot_obb(fig3_trace(), out / "fig3_transition.png",
                 f"Transition (3, 12) -> (3, 3) at update {TRANSITION_UPDATE} -- cf. paper Fig. 3",
                 transitions=[TRANSITION_UPDATE]),
        plot_state_space(runs, out / "fig2b_state_space.png",
                         "OBB of Table 1, r = (3, 12), from several starts -- cf. paper Fig. 2B"),
    ]
    for path in pictures:
        print(f"wrote {path}")
    same = all(run.cycle == runs[0].cycle for run in runs)
    return 0 if same and all(r.verdict != "DIFFERS" for r in table) else 1


def register(sub: argparse._SubParsersAction) -> None:
    p = command(sub, "paper", __doc__, run)
    p.add_argument("--out", default="results/paper", help="folder for the pictures (default: results/paper)")
