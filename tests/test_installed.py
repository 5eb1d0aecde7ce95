"""The package as a user gets it: the wheel (built from the sdist, as `python -m build` does)
installed into a fresh venv outside the checkout, used from an empty folder. Every command
of the README runs there and exits 0, reading only what the wheel carries, and nothing is
written outside the user's folder and the temporary folder (HOME, caches and TMPDIR point
into it)."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import zipfile
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import pytest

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


def source_tree(dest: Path) -> Path:
    """A copy of the checkout's files as git sees them (tracked or new, not ignored; links kept as
    links): what a fresh clone has, without the build's leftovers (an old egg-info would bring
    its file list along)."""
    listed = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=REPO,
                            capture_output=True, text=True, check=True).stdout.split("\0")
    for name in filter(None, listed):
        source, copy = REPO / name, dest / name
        if source.is_symlink() or source.is_file():
            copy.parent.mkdir(parents=True, exist_ok=True)
            if source.is_symlink():
                copy.symlink_to(os.readlink(source))
            else:
                shutil.copy2(source, copy)
    return dest


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel, built from the sdist of the checkout's files (no network: this venv's setuptools)."""
    dist = tmp_path_factory.mktemp("dist")
    tree = source_tree(tmp_path_factory.mktemp("checkout"))
    done = subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(dist), str(tree)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    (built,) = dist.glob("*.whl")
    return built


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


@dataclass
class User:
    """A fresh venv with the wheel installed; `run(args, cwd)` runs one of its commands with
    HOME, caches and TMPDIR in the temporary folder `temp`, from `empty` by default."""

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
    pip = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                          "--no-compile", f"{wheel}[plot,sweep]"], capture_output=True, text=True,
                         env={**env, "HOME": os.environ.get("HOME", str(home)), "XDG_CACHE_HOME": ""})
    assert pip.returncode == 0, pip.stderr[-3000:]
    (work / "empty").mkdir()
    return User(venv, work / "empty", temp, env)


def test_from_an_empty_folder_every_command_runs(user):
    run, empty, temp = user.run, user.empty, user.temp
    checkout = git_status()
    site = next((user.venv / "lib").glob("python3*/site-packages"))
    package = tree(site / "obbcpg")
    assert run(["obbcpg", "--version"]).stdout == f"obbcpg {version('obbcpg')}\n"
    assert run(["python", "-m", "obbcpg", "--version"]).stdout == f"obbcpg {version('obbcpg')}\n"
    run(["obbcpg", "init", "demo"])
    demo = empty / "demo"
    assert sorted(p.name for p in demo.iterdir()) == ["README.md", "models", "scenarios"]
    built = run(["obbcpg", "build"], demo).stdout.splitlines()
    models = len(list((REPO / "fmu_src").glob("*/fmu.toml")))
    assert len(built) == 3 * models and all(line.startswith("built build/") for line in built)  # python, fmi2, fmi3
    for name in EXAMPLES:  # pictures (matplotlib from the venv) of one; the CSV and the summary of all
        scenario = f"scenarios/{name}.toml"
        pictures = [] if name == "hexapod_transitions" else ["--no-plots"]
        shown = run(["obbcpg", "run", scenario, "--fmus", "python", *pictures], demo).stdout
        assert f"results: results/{name}/{name}.csv" in shown
        assert (f"picture: results/{name}/{name}.png" in shown) == (not pictures)
        run(["obbcpg", "run", scenario, "--fmus", "native", "--no-plots", "--out", f"results/{name}_native"], demo)
    checked = run(["obbcpg", "check"], demo).stdout  # every scenario of demo/scenarios, Python flavour
    every = len(list((demo / "scenarios").glob("*.toml")))
    assert every >= len(EXAMPLES) and checked.endswith(f"{every} of {every} scenarios pass\n")
    run(["obbcpg", "paper"], demo)
    run(["obbcpg", "gait", "--model", "models/hexapod.toml", "--updates", "60"], demo)
    run(["obbcpg", "walk", "--updates", "60"], demo)
    run(["obbcpg", "export-ssp", "scenarios/hexapod_transitions.toml"], demo)
    (demo / "small.toml").write_text(SMALL_SWEEP)
    run(["obbcpg", "sweep", "small.toml", "--workers", "1"], demo)
    run(["obbcpg", "animate", "results/hexapod_transitions/hexapod_transitions.csv", "--window", "19:21"], demo)
    assert (demo / "results" / "hexapod_transitions" / "hexapod_transitions.ssp").is_file()
    assert (demo / "results" / "sweeps" / "small.csv").read_text().count("\n") == 3  # header and two runs
    assert (demo / "results" / "hexapod_transitions" / "hexapod_transitions.gif").stat().st_size > 0
    assert sorted(p.name for p in empty.iterdir()) == ["demo"]
    assert sorted(p.name for p in demo.iterdir()) == ["README.md", "build", "models", "results", "scenarios",
                                                      "small.toml"]
    assert tree(site / "obbcpg") == package  # the installed package is read, never written
    assert git_status() == checkout  # nor the checkout
    assert temp.is_dir()


@pytest.mark.parametrize("args, message", [
    (["run", "nope.toml"], "obbcpg run: nope.toml: no such scenario file"),
    (["check", "nope.toml"], "obbcpg check: nope.toml: no such scenario file"),
    (["export-ssp", "nope.toml"], "obbcpg export-ssp: nope.toml: no such scenario file"),
    (["sweep", "nope.toml"], "obbcpg sweep: nope.toml: no such sweep file"),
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
