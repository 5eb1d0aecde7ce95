"""`obbcpg build [FMU ...] [--flavour python|native|all] [--cross] [--force]`: build the FMUs of fmu_src/.

Both flavours by default: the Python flavour (pythonfmu) into build/<Name>.fmu, the native
flavour (C, with the system C compiler: $CC, else cc, gcc or clang) into
build/native/fmi2/<Name>.fmu and build/native/fmi3/<Name>.fmu. Without a C compiler the
native flavour is skipped with one line on stderr and the Python flavour still builds; so
is a native physics FMU (MujocoHexapod) without the mujoco wheel's library.
Each FMU is rebuilt only when what it is built from changed (`--force`: always).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..core.files import FileError
from ..fmi import build
from ..fmi.catalog import discover
from ..fmi.native import build as native
from ..paths import FMU_SRC, build_folder
from . import build_dir_option, command, output_folder

FLAVOURS = ("python", "native", "all")


def _command(args: argparse.Namespace) -> int:
    dest = output_folder(build_folder(), "--build-dir")
    try:
        return _build(args, dest)
    except OSError as error:  # the build folder could not be made: say so, naming it (exit 1)
        if isinstance(error, FileError) or dest.is_dir():
            raise
        raise FileError("create the build folder", dest, error) from None


def _build(args: argparse.Namespace, dest: Path) -> int:
    """Build what `args` asks for into `dest`; the exit code."""
    known = discover()
    if not known:
        raise ValueError(f"{FMU_SRC}: no FMU sources (no folder with an fmu.toml); reinstall obbcpg")
    if args.flavour in ("python", "all"):
        for path, built in build.build(args.fmus, dest, args.force):
            print(f"{'built' if built else 'up to date'} {path}")
    if args.flavour in ("native", "all"):
        with_model = {f.name for f in native.native_folders()}
        names = [n for n in args.fmus if n in with_model] if args.fmus else None
        if args.fmus and not names:
            missing = f"{', '.join(args.fmus)} {'has' if len(args.fmus) == 1 else 'have'} no native model (model.c)"
            if args.flavour == "native":
                raise ValueError(f"{missing}; native: {', '.join(sorted(with_model))}")
            print(f"obbcpg build: {missing}: Python flavour only", file=sys.stderr)
            return 0
        skipped: list[str] = []
        try:
            for made in native.build_native(names, args.force, out_root=dest / "native", cross=args.cross,
                                            skipped=skipped):
                print(f"{'built' if made.rebuilt else 'up to date'} {made.path}")
            for reason in skipped:  # a physics FMU without its engine: one line, the others built
                print(f"obbcpg build: {reason}", file=sys.stderr)
        except native.NoCompiler as error:
            print(f"obbcpg build: {error}", file=sys.stderr)
            return 0 if args.flavour == "all" else 1
        except native.CompileError as error:
            print(f"obbcpg build: {error}", file=sys.stderr)
            return 1
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = command(sub, "build", __doc__, _command)
    p.add_argument("fmus", nargs="*", metavar="FMU", help=f"which ({', '.join(discover())}); default all")
    p.add_argument("--flavour", choices=FLAVOURS, default="all",
                   help="python (pythonfmu), native (C, FMI 2 and FMI 3) or all (default)")
    build_dir_option(p, "--dest")  # its former name
    p.add_argument("--cross", action="store_true", help="native FMUs also with win64 and darwin binaries, "
                   "cross-compiled by zig (pip install 'obbcpg[cross]'); they are not run here")
    p.add_argument("--force", action="store_true", help="rebuild even the FMUs that are up to date")
