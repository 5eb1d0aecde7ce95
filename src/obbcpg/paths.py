"""Where obbcpg's files are: the package's data, read through importlib.resources, and the
user's folders the commands write to.

The data -- `models/` (networks, leg parameters), `fmu_src/` (one folder per FMU),
`scenarios/` (scenarios, reference traces, sweeps) and `examples/` (the notebook) -- is the
package's `data/` folder: in a checkout or an editable install it holds links to the folders
at the top of the repository, in an installed wheel their copies. The paths of an
`fmu.toml` (`network`, `data`) are relative to DATA. What the commands write goes into the
current directory: BUILD (`./build`, or `--build-dir`) and RESULTS (`./results`, or `--out`).
"""

import os
from importlib.resources import files
from pathlib import Path


def _data() -> Path:
    root = files(__package__) / "data"
    if not isinstance(root, Path) or not root.is_dir():
        raise ImportError(f"obbcpg's data ({root}) is not a folder on disk: install obbcpg with pip, unzipped")
    return root


DATA = _data()  #: the folder holding models/, fmu_src/ and scenarios/
MODELS = (DATA / "models").resolve()  #: network and leg-model definitions (TOML)
HEXAPOD = MODELS / "hexapod.toml"  #: the hexapod network
LEG_PARAMS = MODELS / "legs.toml"  #: the leg model's parameters
SCENARIOS = (DATA / "scenarios").resolve()  #: co-simulation scenarios and their reference traces
FMU_SRC = (DATA / "fmu_src").resolve()  #: one folder per FMU
EXAMPLES = (DATA / "examples").resolve()  #: the example notebooks (`obbcpg init` copies them)
BUILD = Path("build")  #: the built FMUs: build/ of the current directory (`--build-dir`)
RESULTS = Path("results")  #: what runs write: results/ of the current directory (`--out`)
#: The environment variable that names the build folder (`--build-dir` sets it for the process).
BUILD_DIR_VARIABLE = "OBBCPG_BUILD_DIR"


def build_folder() -> Path:
    """The build folder in force: $OBBCPG_BUILD_DIR when set (`--build-dir`), else BUILD."""
    return Path(os.environ.get(BUILD_DIR_VARIABLE) or BUILD)


def scenario_folder() -> Path:
    """The scenarios a command takes by default: scenarios/ of the current directory when it
    holds scenario files (a folder of `obbcpg init`, the checkout), else SCENARIOS."""
    here = Path("scenarios")
    return here if any(here.glob("*.toml")) else SCENARIOS
