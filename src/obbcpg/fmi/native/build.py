"""Building the native flavour: C FMUs for FMI 2.0 and FMI 3.0 co-simulation.

For each FMU folder `fmu_src/<Name>/` with a `model.c`, `codegen` writes the generated
headers and both modelDescription.xml files from the folder's `fmu.toml`; the system C
compiler (`$CC`, else cc, gcc or clang) compiles the shared FMI wrapper (`wrappers/fmi2.c` or
`wrappers/fmi3.c`, with `wrappers/instance.c`), the FMU's `model.c` and the model maths its kind
names from `models/` (fmi.kinds `Kind.c_sources`, e.g. `cpg_core.c`) into one shared library, zipped as

    build/native/fmi2/<Name>.fmu   binaries/linux64/<Name>.so
    build/native/fmi3/<Name>.fmu   binaries/x86_64-linux/<Name>.so

The binaries need libc and libm only (no Python). A physics FMU (kind "mujoco", whose
`Kind.libraries` name the engine "mujoco" of LIBRARIES) links
the `libmujoco.so.<version>` of the installed mujoco wheel (`mujoco_library`) and carries
it beside its binary (`binaries/linux64/`), found there through RUNPATH `$ORIGIN`; without
the wheel it is skipped with one line (NoEngine). With `cross`, zig (the PyPI package
ziglang) also compiles the same sources for win64 and darwin (CROSS); those binaries go
into the same .fmu but are not run here (not for a physics FMU: the wheel has MuJoCo for
linux only). An FMU whose inputs (sources, generated files, compiler commands, the MuJoCo
library) are unchanged is left as it is unless `force`.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import subprocess
import zipfile
from dataclasses import dataclass
from pathlib import Path

from ...core.files import check_zip, holding, replace_atomically
from ...paths import BUILD, DATA, FMU_SRC
from ..catalog import folder_declaration
from ..declarations import FmuDeclaration, generation_time
from ..kinds import resolve
from . import codegen

HERE = Path(__file__).resolve().parent
#: The FMI wrappers and the instance machinery every native FMU shares; model.h is what a model implements.
C_WRAPPERS = HERE / "wrappers"
#: The model maths an FMU's model.c calls (knows nothing of FMI).
C_MODELS = HERE / "models"
NATIVE_BUILD = BUILD / "native"
SHARED = FMU_SRC / "_shared"  #: the C every network CPG includes (fmu_src/_shared/), the package's
VERSIONS = (2, 3)
PLATFORM = {2: "linux64", 3: "x86_64-linux"}
#: Cross-compiled binaries (`cross`): zig target, file suffix, platform folder per FMI version.
CROSS = (("x86_64-windows-gnu", ".dll", {2: "win64", 3: "x86_64-windows"}),
         ("x86_64-macos", ".dylib", {2: "darwin64", 3: "x86_64-darwin"}),
         ("aarch64-macos", ".dylib", {3: "aarch64-darwin"}))
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-ffp-contract=off", "-Wall", "-Wextra",
          "-Wno-unused-parameter", "-Wno-unused-function", "-Werror=implicit-function-declaration",
          "-D_POSIX_C_SOURCE=200809L")


class NoCompiler(RuntimeError):
    """No C compiler on this machine."""


class NoEngine(RuntimeError):
    """A physics FMU's engine (the mujoco wheel's library and headers) is not installed."""


class CompileError(RuntimeError):
    """The C compiler refused a native FMU's sources."""


def fmi_headers() -> Path:
    """The FMI 2.0 and 3.0 headers fmpy ships (fmpy/c-code)."""
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


@dataclass(frozen=True)
class MujocoLibrary:
    library: Path  #: libmujoco.so.<version>, as the wheel ships it (its SONAME is its file name)
    include: Path  #: the folder holding mujoco/mujoco.h


def mujoco_library() -> MujocoLibrary:
    """The MuJoCo library and headers of the installed mujoco wheel (found without importing
    it); NoEngine naming what is missing."""
    spec = importlib.util.find_spec("mujoco")
    if spec is None or not spec.origin:
        raise NoEngine("no mujoco package (pip install mujoco): the native physics FMUs are not built")
    folder = Path(spec.origin).parent
    libraries = sorted(folder.glob("libmujoco.so.*"))
    include = folder / "include"
    if not libraries or not (include / "mujoco" / "mujoco.h").is_file():
        raise NoEngine(f"the mujoco package in {folder} has no libmujoco.so.* with include/mujoco/mujoco.h: "
                       "the native physics FMUs are not built")
    return MujocoLibrary(libraries[-1], include)


#: Engine (fmi.kinds Kind.libraries) -> its library and headers, found now (NoEngine if missing).
LIBRARIES = {"mujoco": mujoco_library}


def engines(declaration: FmuDeclaration) -> list[MujocoLibrary]:
    """The libraries of the engines the FMU's kind links; NoEngine when one is not installed."""
    kind = declaration.kind_entry
    return [resolve(kind, name, LIBRARIES, "fmi.native.build.LIBRARIES")() for name in kind.libraries]


def compiler() -> str | None:
    """The C compiler to use: $CC, else the first of cc, gcc, clang on PATH."""
    if os.environ.get("CC"):
        return shutil.which(os.environ["CC"]) or None
    for name in ("cc", "gcc", "clang"):
        found = shutil.which(name)
        if found:
            return found
    return None


def native_folders(root: Path = DATA) -> list[Path]:
    """The FMU folders that have a native model (fmu.toml and model.c), by name."""
    return sorted(p.parent for p in (root / "fmu_src").resolve().glob("*/model.c") if (p.parent / "fmu.toml").exists())


@dataclass(frozen=True)
class NativeBuild:
    name: str
    version: int
    path: Path
    rebuilt: bool
    no_cross: str | None = None  #: with `cross`, why it has no win64 or darwin binary (an engine's)


def _sources(declaration: FmuDeclaration, version: int) -> list[Path]:
    return [C_WRAPPERS / f"fmi{version}.c", C_WRAPPERS / "instance.c", declaration.folder / "model.c"] + \
        [C_MODELS / core for core in declaration.kind_entry.c_sources]


def _dependencies(declaration: FmuDeclaration, root: Path) -> list[Path]:
    """Every file whose content goes into the binary or the modelDescription."""
    files = [path for folder in (C_WRAPPERS, C_MODELS, declaration.folder) for path in sorted(folder.glob("*.[ch]"))]
    files += sorted(SHARED.glob("*.[ch]")) + [declaration.folder / "fmu.toml"]
    files += [root / name for name in declaration.data] + [Path(codegen.__file__), Path(__file__)]
    return files + [engine.library for engine in engines(declaration)]


def generate(declaration: FmuDeclaration, out: Path, root: Path = DATA) -> dict[str, Path]:
    """Write the generated headers (with the leg core, its tables: codegen.legs_tables) and both
    modelDescription.xml files into `out`."""
    out.mkdir(parents=True, exist_ok=True)
    token = codegen.instantiation_token(declaration, _dependencies(declaration, root))
    size = codegen.cpg_size(declaration, root)
    files = {
        "model_config.h": codegen.config_header(declaration, token, size,
                                                codegen.mujoco_state_size(declaration, root)).encode(),
        "model_data.h": codegen.data_header(declaration, root).encode(),
        "fmi2/modelDescription.xml": codegen.model_description_fmi2(declaration, token),
        "fmi3/modelDescription.xml": codegen.model_description_fmi3(declaration, token),
    }
    if C_MODELS / "legs_core.c" in _sources(declaration, VERSIONS[0]):
        files["legs_tables.h"] = codegen.legs_tables().encode()
    written = {}
    for name, content in files.items():
        path = out / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_bytes() != content:
            path.write_bytes(content)
        written[name] = path
    return written


def zig() -> list[str] | None:
    """The command of zig's C compiler (`python -m ziglang cc`), if ziglang is installed."""
    import importlib.util
    import sys

    return [sys.executable, "-m", "ziglang", "cc"] if importlib.util.find_spec("ziglang") else None


def compile_command(declaration: FmuDeclaration, version: int, gen: Path, output: Path, cc: list[str],
                    root: Path = DATA) -> list[str]:
    size = codegen.cpg_size(declaration, root)
    defines = [f"-DCPG_MAX_NEURONS={size[0]}", f"-DCPG_MAX_EDGES={size[1]}"] if size else []
    # SHARED: a folder of fmu_src/ anywhere includes "../_shared/network_cpg_model.c" (SHARED/../_shared)
    includes = [f"-I{gen}", f"-I{declaration.folder}", f"-I{C_WRAPPERS}", f"-I{C_MODELS}", f"-I{fmi_headers()}",
                f"-I{SHARED}"]
    libraries = ["-lm"]
    linked = engines(declaration)
    if linked:  # the wheel's library, found beside the binary at run time
        includes += [f"-I{engine.include}" for engine in linked]
        libraries = [*(str(engine.library) for engine in linked), "-Wl,-rpath,$ORIGIN", "-Wl,--enable-new-dtags",
                     "-lm"]
    return [*cc, *CFLAGS, *defines, *includes, *map(str, _sources(declaration, version)), "-o", str(output),
            *libraries]


def _commands(declaration: FmuDeclaration, version: int, gen: Path, cc: str, cross: bool,
              root: Path) -> list[tuple[list[str], Path, str]]:
    """(compile command, binary, its path in the .fmu) of every binary of one FMU."""
    name = declaration.model_name
    library = gen / f"fmi{version}" / f"{name}.so"
    out = [(compile_command(declaration, version, gen, library, [cc], root), library,
            f"binaries/{PLATFORM[version]}/{name}.so")]
    linked = engines(declaration)
    for engine in linked:  # the engine beside the binary (RUNPATH $ORIGIN)
        out.append(([], engine.library, f"binaries/{PLATFORM[version]}/{engine.library.name}"))
    if cross and not linked:  # an engine's wheel ships it for linux only
        zig_cc = zig()
        if zig_cc is None:
            raise NoCompiler("cross-compiling needs zig, which is not installed: pip install 'obbcpg[cross]'")
        for target, suffix, platforms in CROSS:
            if version in platforms:
                binary = gen / f"fmi{version}" / target / f"{name}{suffix}"
                binary.parent.mkdir(parents=True, exist_ok=True)
                command = compile_command(declaration, version, gen, binary, [*zig_cc, "-target", target], root)
                out.append((command, binary, f"binaries/{platforms[version]}/{name}{suffix}"))
    return out


def _needed_compiler() -> str:
    """The C compiler (`compiler`); NoCompiler saying why there is none."""
    cc = compiler()
    if cc is None:
        wanted = f"CC = {os.environ['CC']!r} is not on PATH" if os.environ.get("CC") else \
            "no C compiler (cc, gcc or clang; or set CC)"
        raise NoCompiler(f"{wanted}: the native FMUs are not built")
    return cc


def build_one(folder: Path, version: int, force: bool = False, out_root: Path = NATIVE_BUILD,
              root: Path = DATA, cross: bool = False) -> NativeBuild:
    """Build one native FMU for FMI `version` (2 or 3), with `cross` its win64 and darwin
    binaries too; NoCompiler if there is no compiler (or no zig for `cross`)."""
    cc = _needed_compiler()
    declaration = folder_declaration(folder)
    name = declaration.model_name
    gen = out_root / "gen" / name
    generated = generate(declaration, gen, root)
    fmu = out_root / f"fmi{version}" / f"{name}.fmu"
    binaries = _commands(declaration, version, gen, cc, cross, root)
    digest = hashlib.sha256("\n".join(" ".join(command) for command, _, _ in binaries).encode())
    for path in _dependencies(declaration, root) + list(generated.values()):
        digest.update(path.read_bytes())
    fingerprint = digest.hexdigest()
    stamp = out_root / f"fmi{version}" / f"{name}.fingerprint"
    linked = engines(declaration)
    no_cross = (f"{PLATFORM[version]} only: {', '.join(engine.library.name for engine in linked)} ships for linux "
                f"only, so no win64 or darwin binary") if cross and linked else None
    if not force and fmu.exists() and stamp.exists() and stamp.read_text() == fingerprint:
        return NativeBuild(name, version, fmu, False, no_cross)
    library_folder = gen / f"fmi{version}"
    for command, binary, _ in binaries:
        if not command:  # a shipped library: a copy beside the binary, so that it runs as built too
            shutil.copyfile(binary, library_folder / binary.name)
            continue
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise CompileError(f"{name} (FMI {version}.0, {binary.name}): the C compiler failed:\n"
                               f"{(result.stderr or result.stdout).strip()}")
    fmu.parent.mkdir(parents=True, exist_ok=True)
    partial = fmu.with_suffix(".fmu.part")
    describe = codegen.model_description_fmi2 if version == 2 else codegen.model_description_fmi3
    try:  # an interrupted build leaves the previous FMU (or none), never a partial one
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("modelDescription.xml", describe(declaration, codegen.instantiation_token(
                declaration, _dependencies(declaration, root)), generation_time()))
            for _, binary, where in binaries:
                archive.write(binary, where)
        check_zip(partial)  # whole before it replaces the last one
        partial.replace(fmu)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    with replace_atomically(stamp) as out:  # after the FMU: a stamp never vouches for another one
        out.write(fingerprint)
    return NativeBuild(name, version, fmu, True, no_cross)


def build_native(names: list[str] | None = None, force: bool = False, versions=VERSIONS,
                 out_root: Path = NATIVE_BUILD, root: Path = DATA, cross: bool = False,
                 skipped: list[str] | None = None) -> list[NativeBuild]:
    """Build every native FMU (or those named) for FMI 2.0 and 3.0 (`cross`: see build_one).
    A physics FMU without its engine raises NoEngine, or with a `skipped` list is left out
    and the one-line reason appended to it (once)."""
    folders = native_folders(root)
    if names:
        known = {f.name: f for f in folders}
        unknown = [n for n in names if n not in known]
        if unknown:
            raise ValueError(f"no native FMU {unknown[0]!r} (native: {', '.join(known)})")
        folders = [known[n] for n in names]
    out = []
    if folders:
        _needed_compiler()  # before the build folder is made
    with holding(out_root):  # one builder per build folder: a second waits, then finds the FMUs up to date
        for folder in folders:
            try:
                engines(folder_declaration(folder))
            except NoEngine as error:
                if skipped is None:
                    raise
                if str(error) not in skipped:
                    skipped.append(str(error))
                continue
            out += [build_one(folder, version, force, out_root, root, cross) for version in versions]
    return out

