"""How the master reaches an FMU: one small adapter per FMI version, over fmpy.

fmpy loads the binary and serves the set-up calls (instantiate, setupExperiment,
start values, initialisation, terminate, free). The hot path -- doStep and the batched
get and set of one value type -- goes straight to the binary's own FMI functions, which
the adapter looks up by their standard names in the loaded library, so the master
needs nothing of fmpy's internals. Both adapters hand the master the same shapes:
`value_call` gives (function, arguments) that the master calls as function(*arguments),
`step_call` gives step(t, h) -> status.

The hot-path functions are fresh ctypes function pointers without argument types, called
with arguments that are ctypes objects already (the instance as c_void_p, counts as
c_size_t, made once): ctypes then converts nothing, which halves the cost of a call
(about 0.6 us instead of 1.2 - 2 us for a get of seven Reals; fmpy's own function objects
check every argument against their declared types).
"""

from __future__ import annotations

import ctypes
import os
import re
import struct
import sys
import tempfile
import zipfile
import zlib
from pathlib import Path
from typing import Any, Callable

from .callbacks import LogSink, fmi3_logger

#: C type of one value of each FMI 2 type the master moves (its stores hold these).
C_TYPES = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}


#: The binaries/ folder of this platform, by FMI version, and the binary's suffix.
PLATFORM = {2: {"linux": "linux64", "darwin": "darwin64", "win32": "win64"}.get(sys.platform, sys.platform),
            3: {"linux": "x86_64-linux", "darwin": "aarch64-darwin", "win32": "x86_64-windows"}.get(sys.platform,
                                                                                                 sys.platform)}
_SUFFIX = {"linux": ".so", "darwin": ".dylib", "win32": ".dll"}.get(sys.platform, "")


#: pythonfmu's file naming a PythonFMU's script, in an extracted FMU: there only in a PythonFMU.
PYTHONFMU_MARKER = Path("resources") / "slavemodule.txt"

#: Characters a file URI carries as they are. pythonfmu 0.7.0 decodes only %20 of the
#: resource URI, so an FMU extracted under any other character cannot find its script
#: (a host crash); FMUs are extracted only into folders named with these.
URI_SAFE = re.compile(r"[A-Za-z0-9/._~-]*")


def extraction_base() -> str:
    """The folder FMUs are extracted under: the temporary folder (TMPDIR) when its
    path needs no percent-encoding in a file URI, else the first such of /tmp, /var/tmp.
    ValueError when there is none."""
    for folder in (tempfile.gettempdir(), "/tmp", "/var/tmp"):
        folder = os.path.realpath(folder)
        if URI_SAFE.fullmatch(folder) and os.path.isdir(folder) and os.access(folder, os.W_OK | os.X_OK):
            return folder
    raise ValueError(f"temporary folder {tempfile.gettempdir()!r}: FMUs cannot be extracted under a path with "
                     f"characters other than letters, digits and /._~-; set TMPDIR to such a folder")


def extraction_folder(label: str) -> Path:
    """A new temporary folder under `extraction_base()`, named obbcpg-<label>-... (label made safe)."""
    return Path(tempfile.mkdtemp(prefix=f"obbcpg-{safe_name(label)}-", dir=extraction_base()))


def safe_name(text: str) -> str:
    """`text` with every character other than letters, digits and _.- replaced by _ (for a file name)."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", text)


#: Most bytes an FMU may extract to: 1 GiB, some 20 times the largest shipped FMU
#: (MujocoHexapod with its bundled MuJoCo, under 50 MB), far below a disk's free space.
MAX_EXTRACTED_BYTES = 2**30
#: Most members an FMU may have: the shipped ones have under 30; 10,000 still extract in
#: well under a second.
MAX_MEMBERS = 10_000


class DamagedFmu(OSError):
    """An FMU whose bytes are damaged (a bad deflate stream, a CRC mismatch) or whose binary
    lacks the FMI functions: the file is unusable as it is (one line naming it)."""


def check_archive(archive: zipfile.ZipFile, where: str) -> None:
    """ValueError (one line naming `where`) when the central directory of `archive` lists more
    than MAX_MEMBERS members or more than MAX_EXTRACTED_BYTES extracted: checked before
    anything is extracted (zipfile never writes more of a member than its listed size)."""
    members = archive.infolist()
    size = sum(member.file_size for member in members)
    if len(members) > MAX_MEMBERS or size > MAX_EXTRACTED_BYTES:
        raise ValueError(f"{where}: {len(members):,} members extracting to {size:,} bytes; an FMU may have at most "
                         f"{MAX_MEMBERS:,} members and {MAX_EXTRACTED_BYTES:,} bytes (1 GiB)")


def extract_fmu(fmu: Path, folder: Path, where: str) -> None:
    """Extract the FMU file `fmu` into `folder`, the one way FMUs are extracted: its size
    bounded first (check_archive), every member name relative with forward slashes (else
    ValueError), DamagedFmu naming `where` and the member whose data is damaged."""
    member = None
    try:
        with zipfile.ZipFile(fmu) as archive:
            check_archive(archive, where)
            for member in archive.infolist():
                name = member.filename
                if "\\" in name or ":" in name or name.startswith("/"):
                    raise ValueError(f"{where}: member {name!r}: an FMU's paths must be relative, with forward "
                                     f"slashes")
                archive.extract(member, folder)
    except (zipfile.BadZipFile, zlib.error, EOFError) as error:
        raise DamagedFmu(f"{where}: the FMU is damaged ({member.filename if member else 'its directory'}: "
                         f"{error})") from None


def extract_instance(scenario, name: str, folder: Path) -> None:
    """Extract the FMU of instance `name` of `scenario` into `folder` (extract_fmu) and check that
    it would load (check_extracted: ValueError naming the scenario's entry)."""
    inst = scenario.instances[name]
    where = f"{scenario.path}: instances.{name}.fmu = {str(inst.fmu)!r}"
    extract_fmu(inst.fmu, folder, where)
    check_extracted(folder, inst.model_identifier, where, inst.fmi_version)


def adapter_for(inst, folder: Path, name: str, sink: LogSink | None = None) -> "Fmi2Adapter | Fmi3Adapter":
    """An adapter, not yet instantiated, of scenario instance `inst` named `name` on its FMU extracted
    in `folder`; `sink` gets an FMI 3 instance's messages (FMI 2 logs through its callbacks).
    DamagedFmu when the binary lacks a function of the standard."""
    try:
        if inst.fmi_version == 3:
            return Fmi3Adapter(folder, inst.guid, inst.model_identifier, name, sink)
        return Fmi2Adapter(folder, inst.guid, inst.model_identifier, name)
    except AttributeError as error:  # fmpy looks up every FMI function as it loads the binary
        binary = f"binaries/{PLATFORM[inst.fmi_version]}/{inst.model_identifier}{_SUFFIX}"
        raise DamagedFmu(f"instances.{name}.fmu = {str(inst.fmu)!r}: {binary} is no FMI {inst.fmi_version} "
                         f"binary (no function {str(error).rsplit(': ', 1)[-1]})") from None


def check_extracted(folder: Path, model_identifier: str, where: str, fmi_version: int = 2) -> None:
    """ValueError (naming `where`) when an extracted FMU would crash the host as it loads:
    no binary for this platform, an ELF binary cut short (loading it raises SIGBUS), or a
    PythonFMU whose script is missing or does not compile (pythonfmu 0.7.0 then crashes)."""
    platform = PLATFORM[fmi_version]
    binary = folder / "binaries" / platform / f"{model_identifier}{_SUFFIX}"
    if not binary.is_file():
        raise ValueError(f"{where}: no binary for {platform} (binaries/{platform}/{binary.name} is missing)")
    problem = _elf_problem(binary.read_bytes()) if sys.platform == "linux" else None
    if problem:
        raise ValueError(f"{where}: binaries/{platform}/{binary.name} is not a loadable library ({problem})")
    module_file = folder / PYTHONFMU_MARKER
    if module_file.is_file():  # a PythonFMU: the script it names must be there and compile
        module = module_file.read_text(errors="replace").strip()
        script = folder / "resources" / f"{module}.py"
        if not module or not script.is_file():
            raise ValueError(f"{where}: resources/slavemodule.txt names {module!r}, but resources/{module}.py "
                             f"is missing")
        try:
            compile(script.read_bytes(), str(script), "exec")
        except (SyntaxError, ValueError) as error:
            raise ValueError(f"{where}: resources/{module}.py does not compile ({error})") from None


def _elf_problem(data: bytes) -> str | None:
    """Why `data` is no whole 64-bit little-endian ELF file (every segment and the section table
    within the file), or None."""
    if data[:4] != b"\x7fELF":
        return "no ELF header"
    if len(data) < 64 or data[4:6] != b"\x02\x01":
        return f"{len(data)} bytes, no 64-bit little-endian ELF header"
    shoff, = struct.unpack_from("<Q", data, 40)
    phoff, = struct.unpack_from("<Q", data, 32)
    phentsize, phnum, shentsize, shnum = struct.unpack_from("<HHHH", data, 54)
    if phoff + phnum * phentsize > len(data) or shoff + shnum * shentsize > len(data):
        return f"cut short: {len(data)} bytes, its tables reach beyond"
    for i in range(phnum):
        offset, filesz = struct.unpack_from("<QxxxxxxxxxxxxxxxxQ", data, phoff + i * phentsize + 8)
        if offset + filesz > len(data):
            return f"cut short: {len(data)} bytes, segment {i} ends at byte {offset + filesz}"
    return None


class _Adapter:
    """What both FMI versions share: the binary's functions, terminate, free."""

    PREFIX = ""  #: fmi2 or fmi3, of the binary's function names
    REAL = INTEGER = ""  #: the names of fmpy's setters of a Real and an Integer start value

    def function(self, name: str) -> Callable[..., int]:
        """The binary's FMI function `name` (fmpy has set its argument and result types)."""
        return getattr(self.fmpy.dll, name)

    def raw(self, name: str) -> Callable[..., int]:
        """The binary's FMI function `name` without argument types (result: the int status):
        every argument must be a ctypes object of the C parameter's type."""
        dll = self.fmpy.dll
        function = dll._FuncPtr((name, dll))
        function.__name__ = name  # for the messages that name a refused call
        return function

    @property
    def native(self) -> bool:
        """No PythonFMU: a compiled model (the C kernel may step it)."""
        return not (Path(self.fmpy.unzipDirectory) / PYTHONFMU_MARKER).is_file()

    def instance(self) -> ctypes.c_void_p:
        """The instantiated component as the raw functions take it."""
        return ctypes.c_void_p(self.component)

    def terminate(self) -> int:
        return self.function(f"{self.PREFIX}Terminate")(self.component)

    def reset(self) -> int:
        """fmi2Reset / fmi3Reset: the instance as right after instantiation (its status), its
        logging on again (a Python FMU's reset makes its Python object anew, logging off)."""
        status = self.function(f"{self.PREFIX}Reset")(self.component)
        if status > 1:
            return status
        return self.function(f"{self.PREFIX}SetDebugLogging")(self.component, True, 0, None)

    def free(self) -> None:
        """Free the instance (if any) and unload the binary; never raises."""
        free = self.function(f"{self.PREFIX}FreeInstance")
        for call in ((lambda: free(self.component)) if self.component else None, self.fmpy.freeLibrary):
            if call is None:
                continue
            try:
                call()
            except Exception:  # noqa: BLE001 -- tear-down goes on
                pass
        self.component = None

    def set_start(self, kind: str, value_reference: int, value: Any) -> None:
        """Set one start value of type Real, Integer, Enumeration, Boolean or String."""
        name = {"Real": self.REAL, "Integer": self.INTEGER, "Enumeration": self.INTEGER,
                "Boolean": "setBoolean"}.get(kind, "setString")
        getattr(self.fmpy, name)([value_reference], [value])

    def exit_initialization(self) -> None:
        self.fmpy.exitInitializationMode()


class Fmi2Adapter(_Adapter):
    """One FMI 2.0 co-simulation instance of an extracted FMU."""

    PREFIX, REAL, INTEGER = "fmi2", "setReal", "setInteger"
    GET = {"Real": "fmi2GetReal", "Integer": "fmi2GetInteger", "Boolean": "fmi2GetBoolean"}
    SET = {"Real": "fmi2SetReal", "Integer": "fmi2SetInteger", "Boolean": "fmi2SetBoolean"}

    def __init__(self, folder: Path, guid: str, model_identifier: str, instance_name: str):
        from fmpy.fmi2 import FMU2Slave

        self.name = instance_name
        #: fmpy's FMU2Slave of the extracted FMU (the loaded binary, the set-up calls)
        self.fmpy = FMU2Slave(guid=guid, unzipDirectory=str(folder), modelIdentifier=model_identifier,
                              instanceName=instance_name)
        self.component = None  #: the fmi2Component, once instantiated

    def value_call(self, direction: str, kind: str, vr, count: int, buffer) -> tuple[Callable[..., int], tuple]:
        """fmi2GetX or fmi2SetX (direction "get" or "set") of value type `kind` on `count`
        values of `buffer` (a ctypes array of C_TYPES[kind]), with its arguments."""
        name = (self.GET if direction == "get" else self.SET)[kind]
        return self.raw(name), (self.instance(), vr, ctypes.c_size_t(count), buffer)

    def step_call(self) -> Callable[[float, float], int]:
        """step(t, h): fmi2DoStep(component, t, h, noSetFMUStatePriorToCurrentPoint = true)."""
        return _stepper(self.raw("fmi2DoStep"), self.instance(), ctypes.c_int(1), ())

    def instantiate(self, callbacks) -> None:
        self.fmpy.instantiate(callbacks=callbacks, loggingOn=True)
        self.component = self.fmpy.component

    def setup_experiment(self, start: float, stop: float) -> None:
        self.fmpy.setupExperiment(startTime=start, stopTime=stop)

    def enter_initialization(self) -> None:
        self.fmpy.enterInitializationMode()


class Fmi3Adapter(_Adapter):
    """One FMI 3.0 co-simulation instance of an extracted FMU.

    FMI 3 adds nValues to the value calls and four results to doStep: `value_call` and
    `step_call` put them into the arguments, so Float64 and Int32 go to the binary with
    no Python in between. An FMI 3 Boolean is one byte, the master's stores hold FMI 2's
    int: a Boolean call converts through a one-byte buffer (inputs only in our FMUs, set
    when they change). FMI 3 has no setupExperiment: start and stop go to
    EnterInitializationMode."""

    PREFIX, REAL, INTEGER = "fmi3", "setFloat64", "setInt32"
    GET = {"Real": "fmi3GetFloat64", "Integer": "fmi3GetInt32", "Boolean": "fmi3GetBoolean"}
    SET = {"Real": "fmi3SetFloat64", "Integer": "fmi3SetInt32", "Boolean": "fmi3SetBoolean"}

    def __init__(self, folder: Path, guid: str, model_identifier: str, instance_name: str,
                 sink: LogSink | None = None):
        from fmpy.fmi3 import FMU3Slave

        self.name = instance_name
        self.sink = sink  #: sink(instance, status, category, message) of the FMU's log
        #: fmpy's FMU3Slave of the extracted FMU (the loaded binary, the set-up calls)
        self.fmpy = FMU3Slave(guid=guid, unzipDirectory=str(folder), modelIdentifier=model_identifier,
                              instanceName=instance_name)
        self.component = None  #: the fmi3Instance, once instantiated
        self.start, self.stop = 0.0, None
        #: eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime of doStep
        self._results = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double())

    def value_call(self, direction: str, kind: str, vr, count: int, buffer) -> tuple[Callable[..., int], tuple]:
        """fmi3GetX or fmi3SetX (direction "get" or "set") of value type `kind` on `count`
        scalar values of `buffer` (a ctypes array of C_TYPES[kind]), with its arguments."""
        name = (self.GET if direction == "get" else self.SET)[kind]
        if kind == "Boolean":
            call = self.function(name)
            call = _boolean_get(call) if direction == "get" else _boolean_set(call)
            call.__name__, call.raw = name, self.raw(name)  # raw: the binary's function, for the kernel
            return call, (self.component, vr, count, buffer, count)
        size = ctypes.c_size_t(count)
        return self.raw(name), (self.instance(), vr, size, buffer, size)

    def step_call(self) -> Callable[[float, float], int]:
        """step(t, h): fmi3DoStep(instance, t, h, noSetFMUStatePriorToCurrentPoint = true,
        then the four results, into buffers of the adapter)."""
        return _stepper(self.raw("fmi3DoStep"), self.instance(), ctypes.c_bool(True),
                        tuple(ctypes.pointer(x) for x in self._results))

    def instantiate(self, callbacks=None) -> None:
        """Instantiate, the FMU's messages going to the sink (`callbacks` is FMI 2's)."""
        self.fmpy.instantiate(loggingOn=True, logMessage=fmi3_logger(self.sink, self.name))
        self.component = self.fmpy.component

    def setup_experiment(self, start: float, stop: float) -> None:
        self.start, self.stop = start, stop

    def enter_initialization(self) -> None:
        self.fmpy.enterInitializationMode(startTime=self.start, stopTime=self.stop)


def _stepper(do_step: Callable[..., int], instance: ctypes.c_void_p, no_set, results: tuple) -> Callable[..., int]:
    """step(t, h) -> status of an argument-type-free doStep(instance, t, h, no_set, *results)."""
    double = ctypes.c_double

    def step(t: float, h: float) -> int:
        return do_step(instance, double(t), double(h), no_set, *results)
    return step


def _boolean_get(get: Callable[..., int]) -> Callable[..., int]:
    def get_boolean(instance, vr, n, values, n_values):
        raw = (ctypes.c_bool * n)()
        status = get(instance, vr, n, raw, n_values)
        values[:n] = [int(x) for x in raw]
        return status
    return get_boolean


def _boolean_set(put: Callable[..., int]) -> Callable[..., int]:
    def set_boolean(instance, vr, n, values, n_values):
        return put(instance, vr, n, (ctypes.c_bool * n)(*[bool(x) for x in values[:n]]), n_values)
    return set_boolean
