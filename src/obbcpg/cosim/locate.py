"""A scenario's `fmu = ...`: an FMU file, relative to the scenario's folder, or one of the
package's FMUs by model name (`fmu = "HexapodCpg"`), found in the build folder in force
(`paths.build_folder()`: ./build, or `--build-dir`) in the flavour asked for:

    python        <build>/<Name>.fmu
    native(-fmi2) <build>/native/fmi2/<Name>.fmu
    native-fmi3   <build>/native/fmi3/<Name>.fmu

A model-named FMU that is not built yet is built there once when the caller asks
(`build_missing`: the CLI and the API do), by the fmi layer's builders (one line on stderr);
else it is an error naming the command that builds it. A file path in a flavour other than
python means the native build beside it: <folder>/native/fmi2|fmi3/<Name>.fmu. Every failure
is one ValueError line with the advice that fits: the command that builds it, or what is
wrong with the path.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from .. import paths
from ..fmi.catalog import discover


def is_model_name(text: str) -> bool:
    """Whether a scenario's fmu entry names a model (no folder, no .fmu) rather than a file."""
    return text.isidentifier()


def flavour_fmu(fmu: Path, flavour: str) -> Path:
    """The FMU file a scenario's `fmu` path means in a flavour (scenario.FLAVOURS)."""
    if flavour == "python":
        return fmu
    return fmu.parent / "native" / ("fmi3" if flavour == "native-fmi3" else "fmi2") / fmu.name


def build_command(name: str, flavour: str) -> str:
    """The command that builds model `name` in `flavour` into the build folder in force."""
    folder = paths.build_folder()
    where = "" if folder == paths.BUILD else f" --build-dir {folder}"
    kind = "python" if flavour == "python" else "native"
    return f"obbcpg build {name} --flavour {kind}{where}"


def _build(name: str, flavour: str, target: Path, where: str) -> None:
    """Build model `name` in `flavour` into the build folder (the Python flavour in a fresh
    process, `fmi.build.build_apart`; the native one, FMI 2 and 3, here), or ValueError saying why not."""
    from ..fmi import build
    from ..fmi.native import build as native

    folder = paths.build_folder()
    print(f"building {target} (first use of {name} in {folder}/)", file=sys.stderr)
    why = "no FMU written"
    try:
        if flavour == "python":
            build.build_apart(name, folder)
        else:
            native.build_native([name], out_root=folder / "native")
    except (ValueError, native.NoCompiler, native.NoEngine, native.CompileError) as error:
        why = str(error).splitlines()[0]
    if not target.is_file():
        raise ValueError(f"{where} = {name!r}: {target} is not built ({why}); build it with "
                         f"`{build_command(name, flavour)}`")


def model_fmu(name: str, flavour: str, where: str, build_missing: bool = False) -> Path:
    """The built FMU of model `name` in `flavour`; when it is missing built first if
    `build_missing`, else ValueError naming the command that builds it. `where` names the
    entry in messages."""
    folder = paths.build_folder()
    python = folder / f"{name}.fmu"
    target = flavour_fmu(python, flavour)
    if target.is_file():
        return target.resolve()
    known = discover()
    if name not in known:
        raise ValueError(f"{where} = {name!r}: no model of that name (models: {', '.join(known)}); "
                         f"give a model name or the path of an .fmu file")
    if not build_missing:
        raise ValueError(f"{where} = {name!r}: {target} is not built; build it with `{build_command(name, flavour)}`")
    _build(name, flavour, target, where)
    return target.resolve()


def file_fmu(text: str, scenario: Path, flavour: str, where: str) -> Path:
    """The FMU file a path entry means (relative to the scenario's folder) in `flavour`, or
    ValueError with the advice that fits."""
    given = (scenario.parent / text).resolve()
    fmu = flavour_fmu(given, flavour)
    if fmu.is_file():
        return fmu
    if fmu != given and given.is_file():
        raise _error(where, text, f"no {flavour} flavour of it ({fmu} does not exist): build the native "
                     f"flavour beside it (`obbcpg build --flavour native`, needs a C compiler)")
    model = Path(text).stem if Path(text).suffix == ".fmu" else None
    by_name = (f"; or name the model, fmu = {model!r}, to use {paths.build_folder()}/"
               if model in discover() else "")
    if not given.parent.is_dir():
        raise _error(where, text, f"no such file: the folder {given.parent} does not exist (the path is "
                     f"relative to the scenario's folder {scenario.parent.resolve()}){by_name}")
    beside = sorted(p.name for p in given.parent.glob("*.fmu"))
    there = f"; FMUs there: {', '.join(beside)}" if beside else "; no .fmu files there"
    raise _error(where, text, f"no such file ({given}){there}{by_name}")


def _error(where: str, text: str, message: str) -> ValueError:
    return ValueError(f"{where} = {text!r}: {message}")


def resolve_fmu(text: str, scenario: Path, flavour: str, where: str, build_missing: bool = False) -> Path:
    """The FMU file of a scenario's `fmu` entry `text` (a model name or a path) in `flavour`
    (a missing model-named one built first if `build_missing`)."""
    if is_model_name(text):
        return model_fmu(text, flavour, where, build_missing)
    return file_fmu(text, scenario, flavour, where)


def entry_text(fmu: Path, model_name: str, folder: Path) -> str:
    """What a scenario file in `folder` writes as `fmu = ...` for the FMU file `fmu` of model
    `model_name`: the model name when `fmu` is that model's build (any flavour) in the build
    folder in force, else the path relative to `folder`."""
    built = paths.build_folder() / f"{model_name}.fmu"
    if fmu.resolve() in {flavour_fmu(built, f).resolve() for f in ("python", "native-fmi2", "native-fmi3")}:
        return model_name
    return Path(os.path.relpath(fmu, folder)).as_posix()
