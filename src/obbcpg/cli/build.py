"""`obbcpg build [FMU ...] [--flavour python|native|all] [--cross] [--force]`: build the FMUs of fmu_src/.

An FMU is a model name of the package or the path of an FMU folder of your own
(`obbcpg build fmu_src/MyriapodCpg`): its manifest's files (`network`, `data`) are relative
to the folder's parent's parent, as the package's are (fmu_src/<Name>/ -> .), and a
`variables_from` it does not have beside it is the package's (`../_shared/network_cpg.toml`).

Both flavours by default: the Python flavour (pythonfmu) into build/<Name>.fmu, the native
flavour (C, with the system C compiler: $CC, else cc, gcc or clang) into
build/native/fmi2/<Name>.fmu and build/native/fmi3/<Name>.fmu. Without a C compiler the
native flavour is skipped with one line on stderr and the Python flavour still builds; so
is a native physics FMU (MujocoHexapod) without the mujoco wheel's library.
Each FMU is rebuilt only when what it is built from changed (`--force`: always).
With `--cross` a native FMU that links an engine (MujocoHexapod: the wheel has MuJoCo for
linux only) gets no win64 or darwin binary, and its line says so.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..core.files import FileError
from ..fmi import build
from ..fmi.catalog import discover, folder_declaration
from ..fmi.native import build as native
from ..paths import FMU_SRC, build_folder
from . import build_dir_option, command, output_folder

FLAVOURS = ("python", "native", "all")


def _split(fmus: list[str]) -> tuple[list[str], list[Path]]:
    """The model names of fmu_src/ and the paths of FMU folders of one's own among the arguments
    (a folder: an argument naming a directory, or with a / in it)."""
    names = [f for f in fmus if "/" not in f and not Path(f).is_dir()]
    return names, [Path(f) for f in fmus if f not in names]


def _built(made: native.NativeBuild) -> str:
    """One line of a native FMU built: with --cross, what it has no binary for."""
    note = f" ({made.no_cross})" if made.no_cross else ""
    return f"{'built' if made.rebuilt else 'up to date'} {made.path}{note}"


def _command(args: argparse.Namespace) -> int:
    dest = output_folder(build_folder(), "--build-dir")
    try:
        return _build(args, dest)
    except OSError as error:  # the build folder could not be made: say so, naming it (exit 1)
        if dest.is_dir() or (isinstance(error, FileError) and error.filename != str(dest)):
            raise
        raise FileError("create the build folder", dest, error) from None


def _build(args: argparse.Namespace, dest: Path) -> int:
    """Build what `args` asks for into `dest`; the exit code."""
    names, folders = _split(args.fmus)
    known = discover()
    if not known:
        raise ValueError(f"{FMU_SRC}: no FMU sources (no folder with an fmu.toml); reinstall obbcpg")
    for folder in folders:
        folder_declaration(folder)  # a bad folder: one line before anything is built
    if args.flavour in ("python", "all"):
        made = build.build(names, dest, args.force) if names or not folders else []
        made += [build.build_folder_fmu(folder, dest, args.force) for folder in folders]
        for path, built in made:
            print(f"{'built' if built else 'up to date'} {path}")
    if args.flavour in ("native", "all"):
        with_model = {f.name for f in native.native_folders()}
        chosen = [n for n in names if n in with_model] if names else None
        own = [f for f in folders if (f / "model.c").is_file()]
        without = [n for n in names if n not in with_model] + [str(f) for f in folders if f not in own]
        if without:
            missing = f"{', '.join(without)} {'has' if len(without) == 1 else 'have'} no native model (model.c)"
            if args.flavour == "native":
                raise ValueError(f"{missing}; native: {', '.join(sorted(with_model))}, or a folder with model.c")
            print(f"obbcpg build: {missing}: Python flavour only", file=sys.stderr)
            if not chosen and not own:
                return 0
        skipped: list[str] = []
        try:
            made = native.build_native(chosen, args.force, out_root=dest / "native", cross=args.cross,
                                       skipped=skipped) if chosen or not (names or folders) else []
            made += [native.build_one(folder, version, args.force, dest / "native", folder.resolve().parent.parent,
                                      args.cross) for folder in own for version in native.VERSIONS]
            for one in made:
                print(_built(one))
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
    p.add_argument("fmus", nargs="*", metavar="FMU", help=f"which ({', '.join(discover())}), or the path of "
                   "an FMU folder of your own (fmu_src/MyCpg: its files relative to the folder's parent's "
                   "parent); default every FMU of the package")
    p.add_argument("--flavour", choices=FLAVOURS, default="all",
                   help="python (pythonfmu), native (C, FMI 2 and FMI 3) or all (default)")
    build_dir_option(p, "--dest")  # its former name
    p.add_argument("--cross", action="store_true", help="native FMUs also with win64 and darwin binaries, "
                   "cross-compiled by zig (pip install 'obbcpg[cross]'); they are not run here")
    p.add_argument("--force", action="store_true", help="rebuild even the FMUs that are up to date")
