"""`obbcpg paper`: every number the paper states beside the model's, and its figures."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..analysis.paper import DISCREPANCY, TRANSITION_UPDATE, fig2a_trace, fig3_trace, format_table, rows
from . import command


def run(args: argparse.Namespace) -> int:
    from ..plot.obb import plot_obb

    table = rows()
    print(format_table(table))
    print()
    print("Note. " + DISCREPANCY)
    out = Path(args.out)
    pictures = [
        plot_obb(fig2a_trace(), out / "fig2a_obb.png",
                 "OBB of Table 1: r = (3, 12), M(0) = (0.66, 0.34) -- cf. paper Fig. 2A"),
        plot_obb(fig3_trace(), out / "fig3_transition.png",
                 f"Transition (3, 12) -> (3, 3) at update {TRANSITION_UPDATE} -- cf. paper Fig. 3",
                 transitions=[TRANSITION_UPDATE]),
    ]
    for path in pictures:
        print(f"wrote {path}")
    return 0 if all(r.verdict != "DIFFERS" for r in table) else 1


def register(sub: argparse._SubParsersAction) -> None:
    p = command(sub, "paper", "compare every number the paper states with the model", __doc__, run)
    p.add_argument("--out", default="results/paper", help="folder for the pictures (default: results/paper)")
