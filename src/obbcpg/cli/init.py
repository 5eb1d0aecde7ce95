"""`obbcpg init DIR`: a folder of your own to edit and run: the example scenarios (with their
reference traces, the per-FMU sets and the sweeps), the model files, the example notebook and
a README of what to try. The scenarios name their FMUs by model (`fmu = "HexapodCpg"`): run
from DIR, they use DIR/build/, where `obbcpg build` puts the FMUs (and where a missing one is
built at first use). DIR must be new or empty, and neither be nor pass through a symbolic link;
it appears whole or not at all.
"""

from __future__ import annotations

import argparse
import errno
import secrets
import shutil
from importlib.metadata import version
from pathlib import Path

from ..paths import EXAMPLES, MODELS, SCENARIOS
from . import command

README = """\
# My obbcpg folder

Written by `obbcpg init` (obbcpg {version}). Run the commands from this folder: the FMUs go
to `build/`, what runs write to `results/` (`--build-dir` and `--out` say otherwise).

    obbcpg build                                       # every FMU, Python and native (C) flavour
    obbcpg run scenarios/hexapod_transitions.toml      # wave -> medium -> tripod: CSV, pictures, summary
    obbcpg run scenarios/hexapod_wave.toml --fmus native --no-plots
    obbcpg check scenarios/hexapod_wave.toml           # a run against the reference traces
    obbcpg gait --model models/hexapod.toml --at 40:1/1   # the network alone (no FMI), one transition
    obbcpg walk                                        # the gait presets walking the leg model
    obbcpg animate results/hexapod_transitions/hexapod_transitions.csv
    obbcpg export-ssp scenarios/hexapod_transitions.toml  # an SSP package for another tool
    obbcpg sweep scenarios/sweeps/gait_map.toml        # 240 runs on Dask: the gait map
    obbcpg paper                                       # every number of the paper beside the model's

## What is here
- `scenarios/*.toml`: co-simulation scenarios. `fmu = "HexapodCpg"` names an FMU by model:
  `build/HexapodCpg.fmu`, or with `--fmus native` (or `fmus = "native"` in the file)
  `build/native/fmi2/HexapodCpg.fmu`; a path to an `.fmu` (relative to the scenario file)
  works too. Beside each scenario: its inputs (`*_in.csv`) and reference traces (`*_ref.csv`,
  `*_ref.opt`) that `obbcpg check` compares runs with; after editing a scenario, write its
  references anew with `obbcpg refs --update scenarios/NAME.toml`.
- `scenarios/fmus/`: each FMU alone, with inputs and references, to check another FMI tool.
- `scenarios/sweeps/`: sweep files (`obbcpg sweep`).
- `transitions.ipynb`: the hexapod through three gaits from Python (`obbcpg.run`,
  `obbcpg.check`; docs/api.md of the package): open it here with Jupyter.
- `models/`: the networks (`hexapod.toml`, `quadruped.toml`) and the leg parameters
  (`legs.toml`) as data, for `obbcpg gait --model` and `obbcpg walk --model`, `--legs`.
  The FMUs carry the package's copies.

`obbcpg COMMAND --help` tells more about each command.
"""


def init_folder(folder: Path) -> list[Path]:
    """Write the example folder into `folder` (new, or empty); the top-level entries written.

    `folder` is resolved first (`new/../scenarios` is scenarios/) and refused (ValueError,
    one line) when it is a folder that is not empty, a file, under a file, or is or passes
    through a symbolic link (dangling or not). Everything is written into a hidden sibling
    that is then renamed into place, so a failure midway leaves nothing: neither a partial
    folder nor the parent folders made for it.
    """
    target = _new_folder(folder)
    made = [parent for parent in target.parents if not parent.exists()]  # the deepest first
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = target.parent / f".{target.name}.obbcpg-init-{secrets.token_hex(4)}"
    moved: list[Path] = []
    try:
        staging.mkdir()
        _write_examples(staging)
        if not target.exists():
            staging.rename(target)
        else:  # an empty folder (perhaps the current directory) stays itself: fill it entry by entry
            for entry in sorted(staging.iterdir()):
                if (target / entry.name).exists():  # put there meanwhile: never replaced
                    raise FileExistsError(errno.EEXIST, "made meanwhile by another", str(target / entry.name))
                moved.append(entry.rename(target / entry.name))
            staging.rmdir()
    except BaseException:
        for path in (staging, *moved):
            _remove(path)
        for parent in made:
            parent.rmdir()
        raise
    return [folder / name for name in sorted(p.name for p in target.iterdir())]


def _new_folder(folder: Path) -> Path:
    """`folder` resolved, after checking that init may write it (see init_folder)."""
    for part in (*reversed(folder.parents), folder):
        if part.is_symlink():
            raise ValueError(f"{folder}: {_named(part, folder)}a symbolic link; give a folder reached without links")
        if part.exists() and not part.is_dir():
            raise ValueError(f"{folder}: {_named(part, folder)}not a folder; give a new folder")
    target = folder.resolve()
    if target.exists() and any(target.iterdir()):
        raise ValueError(f"{folder}: not empty{'' if target == folder.absolute() else f' ({target})'}; "
                         "give a new folder")
    return target


def _remove(path: Path) -> None:
    """Remove the file or folder `path` if it exists."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def _named(part: Path, folder: Path) -> str:
    """'PART is ' when `part` is a folder on the way to `folder`, '' when it is `folder`."""
    return "" if part == folder else f"{part} is "


def _write_examples(folder: Path) -> None:
    """Copy the scenarios, the models and the notebooks into the empty `folder`; write its README."""
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(SCENARIOS, folder / "scenarios", ignore=ignore)
    shutil.copytree(MODELS, folder / "models", ignore=ignore)
    for notebook in sorted(EXAMPLES.glob("*.ipynb")):
        shutil.copyfile(notebook, folder / notebook.name)
    (folder / "README.md").write_text(README.format(version=version("obbcpg")))


def _command(args: argparse.Namespace) -> int:
    for path in init_folder(args.folder):
        print(f"wrote {path}{'/' if path.is_dir() else ''}")
    print(f"next: cd {args.folder} && obbcpg build && obbcpg run scenarios/hexapod_transitions.toml")
    return 0


def register(subparsers) -> None:
    p = command(subparsers, "init", __doc__, _command)
    p.add_argument("folder", type=Path, metavar="DIR", help="the folder to write (new, or empty)")
