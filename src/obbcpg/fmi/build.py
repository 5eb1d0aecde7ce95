"""Building the Python-flavour FMUs: each carries its own private copy of the model core.

Every FMU folder `fmu_src/<Name>/` (found by its `fmu.toml`) holds the pythonfmu script
`<Name>.py`. The FMU bundles the modules of `obbcpg` the script imports (found by
following imports, across subpackages) as a package named `_obbcpg_<hash of their
source>`, and the script's `obbcpg` imports are rewritten to that name. So an FMU runs the
same whether or not the host process has `obbcpg` installed or imported (two FMUs that
carried same-named modules would collide in one process), and two FMUs built from the
same source share one copy. The manifest and its data files go under `resources/`.

An FMU whose sources (script, manifest, bundled modules, data, pythonfmu and obbcpg versions) are
unchanged since its last build is left as it is (`force` rebuilds): its fingerprint is kept
in `resources/obbcpg_fingerprint.txt`.
"""

from __future__ import annotations

import ast
import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from .. import paths
from ..core.files import check_zip, holding
from .catalog import discover, folder_declaration
from .declarations import MANIFEST, FmuDeclaration
from .pythonfmu_fixes import REQUIREMENTS
from .slave import DATA

PACKAGE = Path(__file__).resolve().parents[1]
#: What an FMU needs from the importing Python besides the standard library (requirements.txt).
RUNTIME_REQUIREMENTS = tuple(f"{name}>={'.'.join(map(str, least))}" for name, least in REQUIREMENTS.items())
FINGERPRINT = "obbcpg_fingerprint.txt"

_IMPORT = re.compile(r"^(\s*)(from|import) obbcpg\b", re.MULTILINE)
#: Bundled with every FMU whatever its script imports (the entry module uses it).
FIXES = Path("fmi") / "pythonfmu_fixes.py"

#: Appended to the model module: the class pythonfmu is given. pythonfmu 0.7.0 keeps, at every
#: fmi2Instantiate, a list of the __mro__ of each class it finds and the repr of every class in
#: it (findClass in PySlaveInstance.cpp; about 180 bytes per class): this one has four (itself,
#: Fmi2Slave, ABC, object) where a model class has six or more. Calling it makes the model's
#: instance (type.__call__ returns what __new__ gives; pythonfmu asks for nothing more).
HANDLE_CLASS = '''

from pythonfmu import Fmi2Slave as _Fmi2Slave


class {name}Handle(_Fmi2Slave):
    """What pythonfmu instantiates; it gives a {name} (obbcpg build, see fmi.build.HANDLE_CLASS)."""

    def __new__(cls, **kwargs):
        return {name}(**kwargs)

    # pythonfmu calls this one on the class it holds: the model's, which refuses malformed bytes
    _fmu_state_from_bytes = staticmethod({name}._fmu_state_from_bytes)

    def do_step(self, current_time, step_size):  # never called: the instances are {name}s
        raise NotImplementedError
'''

#: The module pythonfmu loads (resources/<name>.py, named in slavemodule.txt). pythonfmu 0.7.0
#: executes this file again at every fmi2Instantiate (findClass in PySlaveInstance.cpp) and
#: keeps the classes it finds there: a class defined here would be created anew and kept at
#: every instantiate (~9 KiB for ObbCpg). So it only imports; the script is the model module.
#: findClass also releases one reference to the globals it ran in (PyModule_GetDict's borrowed
#: one) per instantiate: `hold_globals` takes one per run, first, so that a run that fails
#: takes it too. See pythonfmu_fixes for the rest.
ENTRY_MODULE = '''"""{name}.fmu: pythonfmu's entry module (written by obbcpg build; the model is {model}.py)."""
from {package}.fmi.pythonfmu_fixes import (check_requirements, drop_repeated_path, hold_globals, import_error,
                                            release_state_at_exit)
hold_globals(globals())
release_state_at_exit(__file__, "{name}")
drop_repeated_path(__file__)
check_requirements("{name}")
try:
    from {model} import {name}Handle  # noqa: F401
except ImportError as error:
    raise ImportError(import_error("{name}", error)) from None
# pythonfmu takes the class by name from sys.modules["{name}"], which is not always this module
# (a test that imported fmu_src/{name}/{name}.py as "{name}", say); globals() is that module's.
globals()["{name}Handle"] = {name}Handle
'''


def _module_file(dotted: str) -> Path:
    """obbcpg.a.b -> its source file."""
    path = PACKAGE.joinpath(*dotted.split(".")[1:])
    return path / "__init__.py" if path.is_dir() else path.with_suffix(".py")


def _imports(path: Path, dotted: str) -> list[str]:
    """The obbcpg modules one file imports (absolute or relative), as dotted names."""
    package = dotted if path.name == "__init__.py" else dotted.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom):
            continue
        if node.level:
            base = package.split(".")[: len(package.split(".")) - node.level + 1]
            module = ".".join(base + ([node.module] if node.module else []))
        else:
            module = node.module or ""
        if not module.startswith("obbcpg"):
            continue
        for alias in node.names:  # `from obbcpg.core import network` names a module
            if _module_file(f"{module}.{alias.name}").exists():
                out.append(f"{module}.{alias.name}")
        out.append(module)
    return out


def core_modules(script: Path, also: tuple[str, ...] = ()) -> list[Path]:
    """The obbcpg source files the script needs (relative to the package), with the modules
    `also` (dotted names) and every package __init__ on the way."""
    wanted: set[str] = set()
    todo = _imports(script, "") + list(also)
    while todo:
        name = todo.pop()
        if name in wanted:
            continue
        wanted.add(name)
        todo.extend(_imports(_module_file(name), name))
    parts = {p for name in wanted for p in [".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 2)]}
    return sorted(_module_file(name).relative_to(PACKAGE) for name in parts)


def vendor_name(modules: list[Path]) -> str:
    """`_obbcpg_` plus a hash of the bundled sources: one name per distinct core."""
    digest = hashlib.sha256()
    for name in modules:
        digest.update(str(name).encode() + b"\0" + (PACKAGE / name).read_bytes())
    return f"_obbcpg_{digest.hexdigest()[:12]}"


def _sources(declaration: FmuDeclaration, modules: list[Path], repo: Path) -> list[tuple[str, Path]]:
    """(name, path) of everything an FMU is built from."""
    folder = declaration.folder
    files = [(f.name, f) for f in sorted(folder.iterdir()) if f.suffix in (".py", ".toml")]
    if declaration.shared_file:
        files += [(f.name, f) for f in sorted(declaration.shared_file.parent.glob("*.toml"))]
    return files + [(str(m), PACKAGE / m) for m in modules] + [(d, repo / d) for d in declaration.data]


def fingerprint(declaration: FmuDeclaration, modules: list[Path], repo: Path) -> str:
    """A hash of everything an FMU is built from."""
    import pythonfmu

    from importlib.metadata import version

    # the versions of pythonfmu and obbcpg (modelDescription's generationTool names both)
    digest = hashlib.sha256(f"pythonfmu {pythonfmu.__version__}\0obbcpg {version('obbcpg')}\0"
                            f"{RUNTIME_REQUIREMENTS}\0".encode())
    digest.update(f"{ENTRY_MODULE}\0{HANDLE_CLASS}\0".encode())  # the generated modules' templates
    for name, path in _sources(declaration, modules, repo):
        digest.update(name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def built_fingerprint(fmu: Path) -> str | None:
    """The fingerprint an existing FMU was built with, if it has one and its modelDescription.xml."""
    try:
        with zipfile.ZipFile(fmu) as archive:
            if "modelDescription.xml" not in archive.namelist():
                return None
            return archive.read(f"resources/{FINGERPRINT}").decode().strip()
    except (OSError, KeyError, zipfile.BadZipFile):
        return None


def flat_manifest(declaration: FmuDeclaration) -> str:
    """The manifest as the FMU carries it: `variables_from` inlined, so it stands alone."""
    text = (declaration.folder / MANIFEST).read_text()
    match = re.search(r'^variables_from\s*=\s*"([^"]+)"\s*$', text, re.MULTILINE)
    if not match:
        return text
    return text[:match.start()] + text[match.end():] + "\n" + declaration.shared_file.read_text()


def stage_resources(declaration: FmuDeclaration, folder: Path, repo: Path = paths.DATA) -> list[Path]:
    """Write what an FMU's slave reads at run time into `folder` (its resources/): the manifest,
    standing alone, and the data files under data/. Returns the top-level entries written."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / MANIFEST).write_text(flat_manifest(declaration))
    for item in declaration.data:
        copy = folder / DATA / item
        copy.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(repo / item, copy)
    return [folder / MANIFEST] + ([folder / DATA] if declaration.data else [])


def build_fmu(declaration: FmuDeclaration, dest: Path, repo: Path = paths.DATA, force: bool = False) -> tuple[Path, bool]:
    """Build one FMU into `dest` unless it is up to date; return its path and whether it was built."""
    from pythonfmu.builder import FmuBuilder

    name = declaration.model_name
    script = declaration.folder / f"{name}.py"
    if not script.is_file():
        raise ValueError(f"{name}: script {script} not found")
    body = declaration.kind_entry.body_module  # made by the kind's name, imported by no script
    modules = sorted({*core_modules(script, (f"obbcpg.{body}",) if body else ()), FIXES})
    package = vendor_name(modules)
    stamp = fingerprint(declaration, modules, repo)
    target = dest / f"{name}.fmu"
    if not force and built_fingerprint(target) == stamp:
        return target, False
    with tempfile.TemporaryDirectory(prefix="obbcpg_build_") as tmp:
        work = Path(tmp)
        for module in modules:
            copy = work / package / module
            copy.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(PACKAGE / module, copy)
        source = _IMPORT.sub(rf"\1\2 {package}", script.read_text())
        model = f"_{name.lower()}_model_{hashlib.sha256(source.encode()).hexdigest()[:12]}"
        (work / f"{model}.py").write_text(source + HANDLE_CLASS.format(name=name))
        staged = work / script.name
        staged.write_text(ENTRY_MODULE.format(name=name, model=model, package=package))
        (work / "requirements.txt").write_text("\n".join(RUNTIME_REQUIREMENTS) + "\n")
        (work / FINGERPRINT).write_text(stamp + "\n")
        project = [work / package, work / f"{model}.py", work / "requirements.txt", work / FINGERPRINT,
                   *stage_resources(declaration, work, repo)]
        # Zipped beside the target under a temporary name, renamed when whole: an interrupted
        # build leaves the previous FMU (or none), never a partial one that looks up to date.
        dest.mkdir(parents=True, exist_ok=True)
        partial = Path(tempfile.mkdtemp(prefix=f".{name}.", dir=dest))
        try:
            built = Path(FmuBuilder.build_FMU(
                staged, dest=partial / target.name, project_files=project,
                canGetAndSetFMUstate=True, canSerializeFMUstate=True,
            ))
            built.chmod(0o644)
            check_zip(built)  # whole before it replaces the last one
            os.replace(built, target)
        finally:
            shutil.rmtree(partial, ignore_errors=True)
        return target, True


def build_folder_fmu(folder: Path, dest: Path = paths.BUILD, force: bool = False) -> tuple[Path, bool]:
    """Build a user's FMU folder (catalog.folder_declaration: its data files relative to the
    folder's parent's parent); its path and whether it was built."""
    return build_fmu(folder_declaration(folder), dest, Path(folder).resolve().parent.parent, force)


def build(names: list[str] | None = None, dest: Path = paths.BUILD, force: bool = False) -> list[tuple[Path, bool]]:
    """Build the named FMUs (default: every folder of fmu_src/); (path, built) for each."""
    known = discover()
    for name in names or ():
        if name not in known:
            raise ValueError(f"unknown FMU {name!r}; known: {', '.join(known)}, or the path of an FMU folder "
                             f"of your own (fmu_src/{name})")
    chosen = [known[n] for n in names] if names else list(known.values())
    with holding(dest):  # one builder per build folder: a second waits, then finds the FMUs up to date
        return [build_fmu(declaration, dest, force=force) for declaration in chosen]


def build_apart(name: str, dest: Path) -> None:
    """`build([name], dest)` in a fresh Python process: pythonfmu's builder copies its package
    from where `pythonfmu` was imported, in a process that has run a pythonfmu FMU the FMU's
    extracted copy (fmi.signal_table). ValueError with the first line of the build's error."""
    done = subprocess.run([sys.executable, "-m", __name__, name, str(dest)], capture_output=True, text=True)
    if done.returncode:
        raise ValueError((done.stderr.strip().splitlines() or ["no FMU written"])[0])


if __name__ == "__main__":  # build_apart's process
    try:
        build([sys.argv[1]], Path(sys.argv[2]))
    except ValueError as error:
        sys.exit(str(error))
