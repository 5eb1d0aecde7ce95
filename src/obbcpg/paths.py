"""Where obbcpg's files are: the package's data, read through importlib.resources, and the
user's folders the commands write to.

The data -- `models/` (networks, leg parameters), `fmu_src/` (one folder per FMU),
`scenarios/` (scenarios, reference traces, sweeps) and `examples/` (the notebook) -- is the
package's `data/` folder: in a checkout or an editable install it holds links to the folders
at the top of the repository, in an installed wheel their copies. The paths of an
`fmu.toml` (`network`, `data`) are relative to DATA. What the commands write goes into the
current directory: BUILD (`./build`, or `--build-dir`) and RESULTS (`./results`, or `--out`).
What the package loads as code without the user naming it -- the C kernel, a sweep worker's
FMUs -- lives in the user's private cache (`private_cache`), never in a folder another user
could write.
"""

import os
import stat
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


#: The environment variable naming the private cache folder (default: $XDG_CACHE_HOME/obbcpg,
#: else ~/.cache/obbcpg).
CACHE_DIR_VARIABLE = "OBBCPG_CACHE_DIR"


class NotPrivate(OSError):
    """A cache folder that another user could write (one line naming it and why)."""


def private_cache(sub: str = "") -> Path:
    """The user's private cache folder, or its sub-folder `sub`: $OBBCPG_CACHE_DIR, else
    $XDG_CACHE_HOME/obbcpg, else ~/.cache/obbcpg. Made with mode 0700 where missing; NotPrivate
    when it, or `sub`, is a link, not a folder, owned by another user or writable by group or
    others -- what is loaded from it must be what this user wrote."""
    base = os.environ.get(CACHE_DIR_VARIABLE) or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "obbcpg")
    folder = Path(os.path.abspath(base))
    folder.parent.mkdir(parents=True, exist_ok=True)
    for path in (folder, folder / sub) if sub else (folder,):
        try:
            path.mkdir(mode=0o700)
        except FileExistsError:
            pass
        check_private(path)
    return folder / sub if sub else folder


def check_private(path: Path, folder: bool = True) -> None:
    """NotPrivate unless `path` (a link is not followed) is a folder (`folder`), else a regular
    file, owned by this user, that no one else can write."""
    info = os.lstat(path)
    kind = "folder" if folder else "file"
    why = ("a link" if stat.S_ISLNK(info.st_mode)
           else f"not a {kind}" if not (stat.S_ISDIR if folder else stat.S_ISREG)(info.st_mode)
           else f"owned by uid {info.st_uid}, not by you (uid {os.geteuid()})" if info.st_uid != os.geteuid()
           else f"mode {stat.S_IMODE(info.st_mode):04o}: others can write it" if info.st_mode & 0o022 else None)
    if why:
        raise NotPrivate(f"cache {kind} {path}: {why}; refusing to load from it (remove it, or set "
                         f"{CACHE_DIR_VARIABLE} to a folder of yours with mode 0700)")
