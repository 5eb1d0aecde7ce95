"""Workarounds for pythonfmu 0.7.0's binary, used by the entry module of every Python-flavour FMU
(`build.ENTRY_MODULE`). Standard library only: this must import where numpy does not.

- `release_state_at_exit`: the abort at process exit ('corrupted double-linked list',
  'free(): corrupted unsorted chunks'). pythonfmu keeps its interpreter guard in a global
  `std::shared_ptr<PyState>` (PySlaveInstance.cpp) that two exit-time handlers release: its
  C++ static destructor (run by exit() from __run_exit_handlers) frees it and leaves the
  pointer behind; then the library destructor `onLibraryUnload` (run later by _dl_fini) calls
  `finalizePythonInterpreter()`, which releases the same pointer again: an atomic decrement
  of 4 bytes inside the freed 128-byte block. When glibc has put that block in its unsorted
  bin the decrement corrupts the free list and the process aborts. The library is never
  unloaded before exit (it has STB_GNU_UNIQUE symbols, so dlclose keeps it).
  We call the binary's exported `finalizePythonInterpreter()` once ourselves from a Python
  atexit handler, which runs before both: it releases the guard while it is alive and empties
  the global, so both later releases do nothing. In a Python host (the host owns the
  interpreter) the guard owns nothing and releasing it only joins its finished thread; in a C
  host (pythonfmu owns the interpreter) the handler runs inside pythonfmu's own Py_Finalize,
  from the static destructor, and then only empties the global.
- `hold_globals`: findClass Py_DECREFs the globals it executed the entry module in, a
  borrowed reference (PyModule_GetDict); without one reference more per execution the dict
  is freed while the module still uses it (a crash at the next instantiate or at exit).
- `drop_repeated_path`: pythonfmu puts the resources folder in front of sys.path at every
  fmi2Instantiate and never takes it out.
- `import_error`: a missing numpy or FMU module named in one line (pythonfmu logs it with
  status fmi2Fatal and fmi2Instantiate returns NULL).
"""

from __future__ import annotations

import atexit
import ctypes
import os
import sys

#: What the FMU needs from the importing Python, with the least version (build writes requirements.txt from it).
REQUIREMENTS = {"numpy": (2, 0)}
_RELEASED: set[str] = set()


def binary_beside(entry_file: str, model_identifier: str) -> str | None:
    """This FMU's Linux binary, from its entry module resources/<id>.py."""
    if not sys.platform.startswith("linux"):
        return None  # on Windows DllMain releases the guard before the static destructors run
    resources = os.path.dirname(os.path.abspath(entry_file))
    return os.path.join(os.path.dirname(resources), "binaries", "linux64", f"{model_identifier}.so")


def release_state_at_exit(entry_file: str, model_identifier: str) -> None:
    """Register, once per binary, an atexit call of its `finalizePythonInterpreter()`."""
    binary = binary_beside(entry_file, model_identifier)
    if binary is None or binary in _RELEASED:
        return
    try:  # only the copy the host already loaded (RTLD_NOLOAD): never load a second one
        release = ctypes.CDLL(binary, mode=os.RTLD_NOW | os.RTLD_NOLOAD).finalizePythonInterpreter
    except (OSError, AttributeError):
        return  # not loaded (e.g. at build time), or a pythonfmu without that function
    release.restype, release.argtypes = None, []
    _RELEASED.add(binary)
    atexit.register(release)


def hold_globals(namespace: dict) -> None:
    """Add back the reference to `namespace` that this execution's findClass will release."""
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))


def drop_repeated_path(entry_file: str) -> None:
    """Keep one entry of this FMU's resources folder in sys.path."""
    resources = os.path.dirname(entry_file)
    while sys.path.count(resources) > 1:
        sys.path.remove(resources)


def check_requirements(fmu: str) -> None:
    """ImportError (one line) unless every runtime requirement imports, in a recent enough version."""
    for name, minimum in REQUIREMENTS.items():
        try:
            module = __import__(name)
        except ImportError as error:
            raise ImportError(import_error(fmu, error, name)) from None
        version = tuple(int(p) for p in module.__version__.split(".")[:2] if p.isdigit())
        if version < minimum:
            raise ImportError(
                f"{fmu}.fmu cannot start: it needs {name} >= {'.'.join(map(str, minimum))}, the Python running it "
                f"({_python()}) imports {name} {module.__version__} from {os.path.dirname(module.__file__)}")


def import_error(fmu: str, error: ImportError, requirement: str | None = None) -> str:
    """One line naming what could not be imported and what to do about it."""
    missing = requirement or getattr(error, "name", None) or "?"
    root = error  # the innermost cause says it best (numpy wraps a failed extension import in advice)
    while isinstance(root.__cause__ or root.__context__, ImportError):
        root = root.__cause__ or root.__context__
    reason = next((line.strip() for line in str(root).splitlines() if line.strip()), type(root).__name__)
    top = missing.split(".")[0]
    if top in REQUIREMENTS:
        need = f"{top} >= {'.'.join(map(str, REQUIREMENTS[top]))}"
        return (f"{fmu}.fmu cannot start: {reason}; it needs {need} importable by the Python running it "
                f"({_python()}): put the site-packages that holds it on PYTHONPATH")
    return (f"{fmu}.fmu cannot start: {reason}; module '{missing}' should come with the FMU "
            f"(resources folder {os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))}): rebuild it with `obbcpg build`")


def _python() -> str:
    return f"Python {sys.version.split()[0]}, prefix {sys.prefix}"
