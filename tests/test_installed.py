"""The package as a user gets it: the wheel (built from the sdist, as `python -m build` does)
installed plainly (no extras) into a fresh venv outside the checkout, used from an empty
folder. Every command of the README runs there and exits 0, reading only what the wheel
carries, and nothing is written outside the user's folder (HOME, caches and TMPDIR point into
a temporary folder that holds nothing afterwards but matplotlib's font cache). The sdist
carries what its tests need.

No network: pip installs the wheel with --no-index, its dependencies found already installed
-- the distributions of this test's own environment that obbcpg's core requires (and what
they require), linked into one folder on the venv's path; no extra is among them."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tarfile
import zipfile
from dataclasses import dataclass
from email.parser import Parser
from importlib.metadata import distribution, version
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from conftest import REPO

EXAMPLES = ["hexapod_transitions", "hexapod_tripod", "hexapod_wave", "paper_fig2a", "paper_fig3",
            "quadruped_walk_trot"]
SMALL_SWEEP = """description = "two flexor reversibilities of the wave scenario"
scenario = "scenarios/hexapod_wave.toml"
[grid]
"cpg.r_flexor" = [1, 5]
"""


def tree(folder: Path) -> dict[str, str]:
    """Relative path -> sha256 of every file under `folder`."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and "__pycache__" not in p.parts}


def git_status() -> str:
    return subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=REPO, capture_output=True,
                          text=True, check=True).stdout


def checkout_files() -> list[str]:
    """The checkout's files as git sees them: tracked or new, not ignored (relative paths)."""
    listed = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=REPO,
                            capture_output=True, text=True, check=True).stdout.split("\0")
    return [name for name in listed if name and ((REPO / name).exists() or (REPO / name).is_symlink())]


def source_tree(dest: Path) -> Path:
    """A copy of the checkout's files as git sees them (links kept as links): what a fresh clone
    has, without the build's leftovers (an old egg-info would bring its file list along)."""
    for name in checkout_files():
        source, copy = REPO / name, dest / name
        if source.is_symlink() or source.is_file():
            copy.parent.mkdir(parents=True, exist_ok=True)
            if source.is_symlink():
                copy.symlink_to(os.readlink(source))
            else:
                shutil.copy2(source, copy)
    return dest


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> Path:
    """The folder of the sdist of the checkout's files and the wheel built from it (no network:
    this venv's setuptools)."""
    dist = tmp_path_factory.mktemp("dist")
    tree = source_tree(tmp_path_factory.mktemp("checkout"))
    done = subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(dist), str(tree)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    return dist


@pytest.fixture(scope="module")
def wheel(dist) -> Path:
    (built,) = dist.glob("*.whl")
    return built


def test_the_sdist_carries_every_file_of_the_checkout_so_its_tests_run(dist):
    (sdist,) = dist.glob("*.tar.gz")
    with tarfile.open(sdist) as archive:
        names = {name.partition("/")[2] for name in archive.getnames()}
    wanted = {name for name in checkout_files() if not name.startswith(".")}  # not .ci/, .gitignore
    assert not wanted - names, sorted(wanted - names)[:10]
    assert {"Makefile", "docs/api.md", "examples/transitions.ipynb", "tests/conftest.py", "tests/cli/test_init.py",
            "models/hexapod.toml", "src/obbcpg/data/models/hexapod.toml"} <= names  # links as the files they name
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]


def test_the_wheel_carries_every_file_of_the_data_folders_and_the_c_sources(wheel):
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
    for folder in ("models", "fmu_src", "scenarios"):
        committed = {f"obbcpg/data/{folder}/{name}" for name in tree(REPO / folder)}
        assert committed and committed <= names, sorted(committed - names)[:5]
    native = {f"obbcpg/fmi/native/{folder}/{p.name}" for folder in ("wrappers", "models")
              for p in (REPO / "src/obbcpg/fmi/native" / folder).iterdir()}
    assert native <= names and "obbcpg/fmi/native/CONTRACT.md" in names
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]
    assert f"obbcpg-{version('obbcpg')}.dist-info/licenses/LICENSE" in names
    with zipfile.ZipFile(wheel) as archive:
        metadata = Parser().parsestr(archive.read(f"obbcpg-{version('obbcpg')}.dist-info/METADATA").decode())
    core = {Requirement(line).name for line in metadata.get_all("Requires-Dist") if "extra ==" not in line}
    assert {"matplotlib", "pillow"} <= core and "plot" in metadata.get_all("Provides-Extra")  # plot: an empty alias


@dataclass
class User:
    """A fresh venv with the wheel installed; `run(args, cwd)` runs one of its commands with
    HOME, caches and TMPDIR in the temporary folder `temp`, from `empty` by default; `pip(args)`
    its pip, offline, with a HOME of its own (pip asks rustc its version, and rustup's rustc
    writes ~/.rustup/)."""

    venv: Path
    empty: Path
    temp: Path
    env: dict

    def run(self, args, cwd=None, code: int = 0) -> subprocess.CompletedProcess:
        done = subprocess.run([str(self.venv / "bin" / args[0]), *map(str, args[1:])], cwd=cwd or self.empty,
                              env=self.env, capture_output=True, text=True)
        assert done.returncode == code, (args, done.stdout[-2000:], done.stderr[-2000:])
        assert "Traceback" not in done.stderr, (args, done.stderr)
        return done

    def pip(self, *args: str) -> subprocess.CompletedProcess:
        done = subprocess.run([str(self.venv / "bin" / "python"), "-m", "pip", "--disable-pip-version-check", *args,
                               "--no-cache-dir", "--no-index"], env={**self.env, "HOME": str(self.venv / "pip-home")},
                              capture_output=True, text=True)
        assert done.returncode == 0, (args, done.stdout[-2000:], done.stderr[-2000:])
        return done


def requirements_installed(metadata: str) -> list:
    """The distributions of this environment that a distribution of METADATA text `metadata`
    requires (no extra of its own), and what they require, once each."""
    found, todo = {}, [(Requirement(line), "") for line in Parser().parsestr(metadata).get_all("Requires-Dist", [])]
    while todo:
        requirement, extra = todo.pop()
        if requirement.marker is not None and not requirement.marker.evaluate({"extra": extra}):
            continue
        name = canonicalize_name(requirement.name)
        if name not in found:
            found[name] = distribution(name)
            todo += [(Requirement(line), "") for line in found[name].requires or []]
        todo += [(Requirement(line), wanted) for wanted in requirement.extras for line in found[name].requires or []]
    return list(found.values())


def link_distributions(distributions, folder: Path) -> Path:
    """A folder holding links to the top-level files and folders (packages, libraries,
    .dist-info) of each of `distributions`: a site-packages of only these."""
    folder.mkdir()
    for dist in distributions:
        top = {Path(name).parts[0] for name in dist.files if not str(name).startswith("..")} - {"__pycache__"}
        for name in top:
            if not (folder / name).exists():
                (folder / name).symlink_to(dist.locate_file(name))
    return folder


@pytest.fixture(scope="module")
def user(wheel, tmp_path_factory) -> User:
    work = tmp_path_factory.mktemp("user")
    temp, venv, home = work / "tmp", work / "venv", work / "tmp" / "home"
    home.mkdir(parents=True)
    env = {key: value for key, value in os.environ.items() if not key.startswith(("OBBCPG_", "PYTHON", "VIRTUAL_ENV"))}
    env.update(HOME=str(home), TMPDIR=str(temp), XDG_CACHE_HOME=str(home / ".cache"),
               XDG_CONFIG_HOME=str(home / ".config"), MPLCONFIGDIR=str(home / "mpl"),
               PATH=f"{venv / 'bin'}{os.pathsep}{env['PATH']}")
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    with zipfile.ZipFile(wheel) as archive:
        metadata = archive.read(f"obbcpg-{version('obbcpg')}.dist-info/METADATA").decode()
    site = next((venv / "lib").glob("python3*/site-packages"))
    (site / "dependencies.pth").write_text(f"{link_distributions(requirements_installed(metadata), work / 'deps')}\n")
    (work / "empty").mkdir()
    user = User(venv, work / "empty", temp, env)
    user.pip("install", "--quiet", "--no-compile", str(wheel))
    return user


def test_from_an_empty_folder_every_command_runs(user):
    run, empty, temp = user.run, user.empty, user.temp
    checkout = git_status()
    site = next((user.venv / "lib").glob("python3*/site-packages"))
    package = tree(site / "obbcpg")
    assert run(["obbcpg", "--version"]).stdout == f"obbcpg {version('obbcpg')}\n"
    assert run(["python", "-m", "obbcpg", "--version"]).stdout == f"obbcpg {version('obbcpg')}\n"
    run(["obbcpg", "init", "demo"])
    demo = empty / "demo"
    assert sorted(p.name for p in demo.iterdir()) == ["README.md", "models", "scenarios", "transitions.ipynb"]
    built = run(["obbcpg", "build"], demo).stdout.splitlines()
    models = len(list((REPO / "fmu_src").glob("*/fmu.toml")))
    assert len(built) == 3 * models and all(line.startswith("built build/") for line in built)  # python, fmi2, fmi3
    for name in EXAMPLES:  # every example in C; pictures (matplotlib from the venv) of one, in Python
        run(["obbcpg", "run", f"scenarios/{name}.toml", "--fmus", "native", "--no-plots", "--out",
             f"results/{name}_native"], demo)
    shown = run(["obbcpg", "run", "scenarios/hexapod_transitions.toml", "--fmus", "python"], demo).stdout
    assert "results: results/hexapod_transitions/hexapod_transitions.csv" in shown
    assert "picture: results/hexapod_transitions/hexapod_transitions.png" in shown
    checked = run(["obbcpg", "check", "--fmus", "native"], demo).stdout  # every scenario of demo/scenarios
    every = len(list((demo / "scenarios").glob("*.toml")))
    assert every >= len(EXAMPLES) and checked.endswith(f"{every} of {every} scenarios pass\n")
    run(["obbcpg", "check", "scenarios/hexapod_transitions.toml"], demo)  # the Python flavour
    run(["obbcpg", "paper"], demo)
    run(["obbcpg", "gait", "--model", "models/hexapod.toml", "--updates", "60"], demo)
    run(["obbcpg", "walk", "--updates", "60"], demo)
    run(["obbcpg", "export-ssp", "scenarios/hexapod_transitions.toml"], demo)
    (demo / "small.toml").write_text(SMALL_SWEEP)
    refused = run(["obbcpg", "sweep", "small.toml", "--workers", "1"], demo, code=2).stderr  # an extra
    assert refused == "obbcpg sweep: dask[distributed] is not installed (for sweeps): pip install 'obbcpg[sweep]'\n"
    run(["obbcpg", "animate", "results/hexapod_transitions/hexapod_transitions.csv", "--window", "19:21"], demo)
    assert (demo / "results" / "hexapod_transitions" / "hexapod_transitions.ssp").is_file()
    assert (demo / "results" / "hexapod_transitions" / "hexapod_transitions.gif").stat().st_size > 0
    assert sorted(p.name for p in empty.iterdir()) == ["demo"]
    assert sorted(p.name for p in demo.iterdir()) == ["README.md", "build", "models", "results", "scenarios",
                                                      "small.toml", "transitions.ipynb"]
    assert tree(site / "obbcpg") == package  # the installed package is read, never written
    assert git_status() == checkout  # nor the checkout
    # outside the folder: only matplotlib's font cache and the user's private cache (the C kernel)
    cache = temp / "home" / ".cache" / "obbcpg"
    assert sorted(str(p.relative_to(temp)) for p in temp.rglob("*") if "mpl" not in p.parts
                  and cache not in p.parents) == ["home", "home/.cache", "home/.cache/obbcpg"]
    assert all(p.name.startswith("obbcpg_kernel-") for p in cache.rglob("*") if p.is_file())
    assert cache.stat().st_mode & 0o777 == 0o700


def test_the_plot_extra_still_installs_and_adds_nothing(user, wheel):
    done = user.pip("install", "--dry-run", f"{wheel}[plot]")
    assert "Would install" not in done.stdout, done.stdout  # all there: the plain install had it all


@pytest.mark.parametrize("args, message", [
    (["run", "nope.toml"], "obbcpg run: nope.toml: no such scenario file"),
    (["check", "nope.toml"], "obbcpg check: nope.toml: no such scenario file"),
    (["export-ssp", "nope.toml"], "obbcpg export-ssp: nope.toml: no such scenario file"),
    (["sweep", "nope.toml"], "obbcpg sweep: dask[distributed] is not installed (for sweeps): pip install "),
    (["build", "Quadcopter"], "obbcpg build: unknown FMU 'Quadcopter'; known: HexapodCpg, LegDynamics, "),
    (["init", "."], "obbcpg init: .: not empty; give a new folder"),
    (["animate", "nope.csv"], "obbcpg animate: nope.csv: no such result file"),
    (["gait", "--model", "nope.toml"], "obbcpg gait: "),
    (["walk", "--legs", "nope.toml"], "obbcpg walk: "),
    (["refs", "nope.toml", "--update"], "obbcpg refs: nope.toml: no such scenario file"),
])
def test_bad_input_to_the_installed_package_is_one_line_and_exit_2(user, tmp_path, args, message):
    (tmp_path / "x").write_text("")
    done = user.run(["obbcpg", *args], cwd=tmp_path, code=2)
    assert len(done.stderr.splitlines()) == 1 and done.stderr.startswith(message), done.stderr
