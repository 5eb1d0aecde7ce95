"""The `obbcpg` command line: one module per command, each with `register(subparsers)`;
a command parses its arguments, calls the library and prints. This file only dispatches.

Exit codes: 0 success, 1 a check or a run failed, 2 bad input (one line on stderr).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from pathlib import Path

#: Modules that each define `register(subparsers)`, in the order `--help` lists them.
COMMAND_MODULES = ("paper", "gait", "build", "run", "animate", "sweep", "export_ssp", "walk", "refs", "check")


def command(subparsers, name: str, help: str, description: str | None, run) -> argparse.ArgumentParser:
    """Add command `name` (its --help shows `description` as written) that calls `run(args)`."""
    parser = subparsers.add_parser(name, help=help, description=description,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.set_defaults(func=run)
    return parser


def file_argument(parser: argparse.ArgumentParser, name: str, what: str) -> argparse.ArgumentParser:
    """Add the positional argument `name`: one file, `what` says which; returns the parser."""
    parser.add_argument(name, type=Path, metavar=name.upper(), help=what)
    return parser


def network_option(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add --model FILE, the network file a command runs (default: the hexapod's); returns the parser."""
    from ..paths import HEXAPOD

    parser.add_argument("--model", type=Path, default=HEXAPOD, help="network file (default %(default)s)")
    return parser


def _warning_line(message, category, filename, lineno, file=None, line=None):
    print(f"warning: {message}", file=sys.stderr if file is None else file)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="obbcpg", description="OBB central pattern generator: FMUs, co-simulation, checks.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    args = parser.parse_args(argv)
    warnings.showwarning = _warning_line
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # the reader (e.g. `| head`) stopped reading: not an error of ours
        sys.stderr.close()
        return 0
    except (ValueError, OSError) as error:
        print(f"obbcpg {args.command}: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"obbcpg {args.command}: interrupted", file=sys.stderr)
        return 130

