"""`obbcpg init DIR`: a folder of your own to edit and run: the example scenarios (with their
reference traces, the per-FMU sets and the sweeps), the model files and a README of what to
try. The scenarios name their FMUs by model (`fmu = "HexapodCpg"`): run from DIR, they use
DIR/build/, where `obbcpg build` puts the FMUs (and where a missing one is built at first use).
"""

from __future__ import annotations

import argparse
import shutil
from importlib.metadata import version
from pathlib import Path

from ..paths import MODELS, SCENARIOS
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
- `models/`: the networks (`hexapod.toml`, `quadruped.toml`) and the leg parameters
  (`legs.toml`) as data, for `obbcpg gait --model` and `obbcpg walk --model`, `--legs`.
  The FMUs carry the package's copies.

`obbcpg COMMAND --help` tells more about each command.
"""


def init_folder(folder: Path) -> list[Path]:
    """Write the example folder into `folder` (new, or empty); the top-level entries written."""
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise ValueError(f"{folder}: {'not empty' if folder.is_dir() else 'not a folder'}; give a new folder")
    folder.mkdir(parents=True, exist_ok=True)
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(SCENARIOS, folder / "scenarios", ignore=ignore)
    shutil.copytree(MODELS, folder / "models", ignore=ignore)
    (folder / "README.md").write_text(README.format(version=version("obbcpg")))
    return [folder / "README.md", folder / "scenarios", folder / "models"]


def _command(args: argparse.Namespace) -> int:
    for path in init_folder(args.folder):
        print(f"wrote {path}{'/' if path.is_dir() else ''}")
    print(f"next: cd {args.folder} && obbcpg build && obbcpg run scenarios/hexapod_transitions.toml")
    return 0


def register(subparsers) -> None:
    p = command(subparsers, "init", __doc__, _command)
    p.add_argument("folder", type=Path, metavar="DIR", help="the folder to write (new, or empty)")
