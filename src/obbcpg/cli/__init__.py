"""The `obbcpg` command line: one module per command, each with `register(subparsers)`;
a command parses its arguments, calls the library and prints. This file only dispatches.

Exit codes: 0 success, 1 a check, a run or a build failed (an OS error too: disk full, a
read-only folder, a results file in use), 2 bad input (one line on stderr), 130 Ctrl-C or
SIGTERM.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
import warnings
from pathlib import Path

from ..core.files import FileError

#: Command -> what `obbcpg --help` says of it, in the order it lists them. Each is the module
#: of its name (`-` as `_`) defining `register(subparsers)`; only the command run is imported
#: (with what it needs: numpy, fmpy, matplotlib, Dask), so `--help` and `--version` start fast.
COMMANDS = {
    "init": "write a folder of your own: example scenarios, model files, the notebook, a README",
    "paper": "compare every number the paper states with the model",
    "gait": "run a legged CPG network through gait transitions; metrics and diagram",
    "build": "build the FMUs into build/ (Python flavour) and build/native/ (C)",
    "run": "co-simulate a scenario (FMUs, connections, schedule); CSV, picture, summary",
    "animate": "animate a hexapod run: body, feet, network (GIF/MP4)",
    "sweep": "many runs of a scenario or of the network core on Dask; CSV row per run, picture",
    "export-ssp": "write a scenario as an SSP 1.0 package (.ssp)",
    "walk": "drive the leg model with the CPG's gait presets; speeds and figure",
    "refs": "write a scenario's reference traces (exact core and leg model, no FMI)",
    "check": "compare a run (through the FMUs, or --result FILE) with the reference traces",
}


def command(subparsers, name: str, description: str | None, run) -> argparse.ArgumentParser:
    """Add command `name` (its --help shows `description` as written) that calls `run(args)`."""
    parser = subparsers.add_parser(name, help=COMMANDS[name], description=description,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.set_defaults(func=run)
    return parser


#: What a command looks for before it starts -> its modules: "plot" (matplotlib, pillow) are
#: dependencies of obbcpg, "sweep" is the extra of that name.
EXTRAS = {"plot": ("matplotlib", "PIL"), "sweep": ("distributed",)}


def require(extra: str, what: str, instead: str = "") -> None:
    """ValueError (one line, naming the pip command) when a module of `extra` is not installed:
    `what` (e.g. "pictures") needs it; `instead` says how to do without."""
    import importlib.util

    missing = next((name for name in EXTRAS[extra] if importlib.util.find_spec(name) is None), None)
    if missing is not None:
        package = {"PIL": "pillow", "distributed": "dask[distributed]"}.get(missing, missing)
        install = package if extra == "plot" else f"'obbcpg[{extra}]'"
        raise ValueError(f"{package} is not installed (for {what}): pip install {install}{instead}")


class ProgressBar:
    """A one-line progress bar on stderr (only used when stderr is a terminal): the fraction
    done and the simulated time t (s) reached, by default that fraction of start..stop."""

    def __init__(self, label: str, stop: float, start: float, width: int = 40):
        self.label, self.stop, self.start, self.width = label, stop, start, width

    def __call__(self, fraction: float, t: float | None = None) -> None:
        done = int(self.width * fraction)
        t = self.start + fraction * (self.stop - self.start) if t is None else t
        sys.stderr.write(f"\r{self.label} [{'#' * done}{'.' * (self.width - done)}] {100 * fraction:3.0f}%  "
                         f"t = {t:g} s ")
        sys.stderr.flush()

    def end(self) -> None:
        sys.stderr.write("\n")


def file_argument(parser: argparse.ArgumentParser, name: str, what: str) -> argparse.ArgumentParser:
    """Add the positional argument `name`: one file, `what` says which; returns the parser."""
    parser.add_argument(name, type=Path, metavar=name.upper(), help=what)
    return parser


def build_dir_option(parser: argparse.ArgumentParser, *aliases: str) -> argparse.ArgumentParser:
    """Add --build-dir DIR (and `aliases`), the build folder the command's FMUs are found and
    built in; returns the parser."""
    parser.add_argument("--build-dir", *aliases, dest="build_dir", type=Path, metavar="DIR",
                        help="build folder (default: $OBBCPG_BUILD_DIR, else build/ of the current directory)")
    return parser


def output_file(path: Path | None, option: str, what: str) -> Path | None:
    """`path` of an output option (`option` names it; `what` says what it is), refused with
    ValueError when it is an existing folder."""
    if path is not None and path.is_dir():
        raise ValueError(f"{option} {path}: a folder; give {what} to write")
    return path


def output_folder(path: Path | None, option: str) -> Path | None:
    """`path` of an output-folder option, refused with ValueError when it exists and is not a folder."""
    if path is not None and path.exists() and not path.is_dir():
        raise ValueError(f"{option} {path}: not a folder; give the folder to write the results into")
    return path


def shown(path: Path) -> str:
    """`path` as a user knows it: a file of the package's models/ as "the package's
    models/NAME" (not its site-packages path), any other as given."""
    from ..paths import MODELS

    try:
        return f"the package's models/{Path(path).resolve().relative_to(MODELS)}"
    except ValueError:
        return str(path)


def network_option(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add --model FILE, the network file a command runs (default: the hexapod's); returns the parser."""
    from ..paths import HEXAPOD

    parser.add_argument("--model", type=Path, default=HEXAPOD,
                        help="network file (default: the package's models/hexapod.toml)")
    return parser


def _warning_line(message, category, filename, lineno, file=None, line=None):
    print(f"warning: {' '.join(str(message).split())}", file=sys.stderr if file is None else file)


def _terminated(signum, frame):
    """SIGTERM: stop as Ctrl-C does (temporary files removed, rows kept, exit 130)."""
    raise KeyboardInterrupt


def _os_error(error: OSError) -> str:
    """An OS error as one line naming its file (a FileError also names the operation)."""
    if isinstance(error, FileError) or not error.filename:
        return str(error)
    files = f"{error.filename} -> {error.filename2}" if error.filename2 else str(error.filename)
    return f"{files}: {error.strerror or error}"


def main(argv: list[str] | None = None) -> int:
    from importlib.metadata import version

    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog="obbcpg", description="OBB central pattern generator: FMUs, co-simulation, checks.")
    parser.add_argument("--version", action="version", version=f"obbcpg {version('obbcpg')}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    chosen = next((word for word in argv if not word.startswith("-")), None)
    for name, help in COMMANDS.items():
        if name == chosen:
            importlib.import_module(f"{__name__}.{name.replace('-', '_')}").register(sub)
        else:
            sub.add_parser(name, help=help)
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # with the command's usage, not the top level's (exit 2)
        sub.choices[args.command].error(f"unrecognized arguments: {' '.join(unknown)}")
    warnings.showwarning = _warning_line
    if getattr(args, "build_dir", None) is not None:  # for every layer, and for the processes it starts
        from ..paths import BUILD_DIR_VARIABLE

        os.environ[BUILD_DIR_VARIABLE] = str(args.build_dir.resolve())
    previous = signal.signal(signal.SIGTERM, _terminated) if threading.current_thread() is threading.main_thread() \
        else None
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # the reader (e.g. `| head`) stopped reading: not an error of ours
        sys.stderr.close()
        return 0
    except ValueError as error:
        print(f"obbcpg {args.command}: {error}", file=sys.stderr)
        return 2
    except OSError as error:  # the input was fine; the system refused (disk full, read-only folder, ...)
        print(f"obbcpg {args.command}: {_os_error(error)}", file=sys.stderr)
        return 1
    except RuntimeError as error:  # a build that failed (a C compiler, pythonfmu's builder): not the input
        print(f"obbcpg {args.command}: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as interrupt:  # its text, if any, says what was kept: still one line
        print(f"obbcpg {args.command}: {interrupt.args[0] if interrupt.args else 'interrupted'}", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
