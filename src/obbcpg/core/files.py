"""Reading the project's TOML files, writing files whole, and naming OS errors: every
problem is one line that names the file (and, for an OS error, the operation).

`read_toml` serves every TOML file (scenario, sweep, network, leg parameters, FMU
manifest): a missing file, a folder, a file over MAX_TOML_BYTES, text that is not UTF-8,
bad TOML and tables or arrays nested deeper than MAX_TOML_DEPTH are a ValueError of one
line. `TomlReader` checks the entries of a file kind whose errors name the entry
(scenario, sweep), with `suggest`'s "did you mean". `FileError` is an OSError whose text
says what was being done to which file; code that writes wraps its OS errors in one with
`naming`. `replace_atomically` and `temporary_beside` write a file under a temporary name
beside it and rename it when complete, so a reader never sees half a file. `hold_lock`
and `holding` make one process at a time the writer of something (a sweep's results
file, a build folder): an exclusive flock on a lock file that names its holder's pid.
"""

from __future__ import annotations

import difflib
import errno as _errno
import fcntl
import os
import re
import secrets
import time
import tomllib
import zipfile
from collections.abc import Collection, Iterable
from contextlib import contextmanager
from pathlib import Path
from typing import Any

#: Largest TOML file read (bytes): the largest shipped one is a few KiB.
MAX_TOML_BYTES = 4 * 2**20
#: Deepest nesting of tables and arrays in a TOML file (the shipped files need at most 5).
MAX_TOML_DEPTH = 16
#: Control characters a text entry (a description, a label) may not hold: C0 but tab, DEL, C1.
#: They would reach a terminal raw (ESC sequences) and an SSD ill-formed (XML 1.0 has no U+0000-U+001F).
_CONTROL = re.compile("[\x00-\x08\x0a-\x1f\x7f-\x9f]")


def _depth(value: Any) -> int:
    """Nesting depth of tables and arrays (a scalar is 0), without recursion."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        item, level = stack.pop()
        if isinstance(item, dict):
            children = item.values()
        elif isinstance(item, list):
            children = item
        else:
            continue
        deepest = max(deepest, level + 1)
        if deepest > MAX_TOML_DEPTH:
            return deepest
        stack.extend((child, level + 1) for child in children)
    return deepest


def read_toml(path: str | Path, kind: str) -> dict:
    """The table of the TOML file `path`, a `kind` file (scenario, sweep, network, ...);
    ValueError of one line naming the file for anything that is not a readable TOML file
    within the limits above."""
    path = Path(path)
    try:
        if path.is_dir():
            raise ValueError(f"{path}: a folder, not a {kind} file")
        with open(path, "rb") as stream:
            raw = stream.read(MAX_TOML_BYTES + 1)
    except FileNotFoundError:
        raise ValueError(f"{path}: no such {kind} file") from None
    except OSError as error:
        raise ValueError(f"{path}: cannot read the {kind} file: {error.strerror or error}") from None
    if len(raw) > MAX_TOML_BYTES:
        raise ValueError(f"{path}: not a {kind} file: over {MAX_TOML_BYTES // 2**20} MiB")
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as error:
        raise ValueError(f"{path}: not a {kind} file: not UTF-8 text (byte {error.start})") from None
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path}: not valid TOML: {error}") from None
    except RecursionError:
        raise ValueError(f"{path}: not a {kind} file: tables or arrays nested more than {MAX_TOML_DEPTH} "
                         f"deep") from None
    if _depth(data) > MAX_TOML_DEPTH:
        raise ValueError(f"{path}: not a {kind} file: tables or arrays nested more than {MAX_TOML_DEPTH} deep")
    return data


def suggest(word: str, choices: Iterable[str]) -> str:
    """" (did you mean 'x'?)" naming the choice closest to `word`, else " (known: a, b, ...)"."""
    close = difflib.get_close_matches(word, list(choices), n=1)
    return f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(sorted(choices))})"


class TomlReader:
    """Checks the entries of one TOML file of a kind (or of a dict made in Python: `path` is
    then where its file would be); every error names the file (`label`: default the path)
    and the entry. An unknown key among `top_keys` met inside a table gets `top_hint`
    appended (in TOML such a key belongs before the first [table])."""

    def __init__(self, path: Path, label: str | None = None, top_keys: Collection[str] = (), top_hint: str = ""):
        self.path = path
        self.label = str(path) if label is None else label
        self.top_keys = top_keys
        self.top_hint = top_hint

    def fail(self, message: str) -> ValueError:
        """A ValueError of one line: the file, then `message`."""
        return ValueError(f"{self.label}: {message}")

    def check_keys(self, table: dict, allowed: Collection[str], where: str) -> None:
        """ValueError naming the first key of `table` (the entry `where`, "" for the top level)
        not in `allowed`, with the closest allowed one."""
        for key in table:
            if key not in allowed:
                hint = suggest(key, allowed)
                toml_hint = self.top_hint if key in self.top_keys and where else ""
                raise self.fail(f"{where + '.' if where else ''}{key}: unknown entry{hint}{toml_hint}")

    def text(self, value: Any, where: str) -> str:
        """`value`, the entry `where`, checked to be a text of one line without control characters
        (a tab aside): ValueError naming the entry and the first such character."""
        if not isinstance(value, str):
            raise self.fail(f"{where} = {value!r}: must be a text")
        bad = _CONTROL.search(value)
        if bad:
            raise self.fail(f"{where}: character {bad.start() + 1} is the control character U+{ord(bad.group()):04X}; "
                            f"a text is one line of printable characters (a tab aside)")
        return value

    def description(self, data: dict, allowed: Collection[str]) -> str:
        """The `description` text of a file's top-level table, whose keys must be among `allowed`."""
        self.check_keys(data, allowed, "")
        return self.text(data.get("description", ""), "description")


@contextmanager
def replace_atomically(path: str | Path, mode: str = "w"):
    """A stream to write `path` through: a temporary file beside it, renamed over `path`
    when the block ends without error (else removed), so readers -- and a concurrent writer
    of the same file -- only ever see a whole file. The folder is created; the file gets
    the permissions of a new file (umask), not mkstemp's 0600. An OS error is a FileError
    naming `path` (not the temporary file)."""
    with temporary_beside(path) as tmp:
        with naming("write", path), open(tmp, mode, **({"newline": ""} if "b" not in mode else {})) as out:
            yield out
            out.flush()
            os.fsync(out.fileno())


@contextmanager
def temporary_beside(path: str | Path):
    """A temporary file name beside `path`, with its suffix (for writers that pick the format
    by it), renamed over `path` when the block ends without error, else removed. OS errors
    are FileErrors naming `path`."""
    path = Path(path)
    with naming("write", path):
        path.parent.mkdir(parents=True, exist_ok=True)
    tmp = None
    try:  # the name is known before the file exists: a signal at any point still removes it
        with naming("write", path):
            while True:
                tmp = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp{path.suffix}"
                try:
                    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
                    break
                except FileExistsError:
                    continue
        yield tmp
        with naming("write", path):
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            os.replace(tmp, path)
    except BaseException:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass
        raise


class FileError(OSError):
    """An OS error while doing `operation` (a verb: write, create, lock, ...) to `path`."""

    def __init__(self, operation: str, path: str | Path, error: OSError):
        super().__init__(error.errno, error.strerror or str(error), str(path))
        self.operation = operation

    def __str__(self) -> str:
        code = f" ({_errno.errorcode[self.errno]})" if self.errno in _errno.errorcode else ""
        return f"cannot {self.operation} {self.filename}: {self.strerror}{code}"


@contextmanager
def naming(operation: str, path: str | Path):
    """Turn an OSError raised in the block into a FileError naming `operation` and `path`."""
    try:
        yield
    except FileError:
        raise
    except OSError as error:
        raise FileError(operation, path, error) from None


#: The width of the pid in a lock file (padded, written in one call).
PID_WIDTH = 20


class Locked(OSError):
    """Another process holds a lock file; `holder`: the pid it names (or "unknown")."""

    def __init__(self, path: Path, holder: str):
        super().__init__(f"{path}: held by process {holder}")
        self.path, self.holder = path, holder


def _holder(fd: int) -> str:
    """The pid a lock file names; its holder writes it just after locking, so an empty file is
    read again for up to a second (then "unknown")."""
    for _ in range(100):
        text = os.pread(fd, PID_WIDTH + 1, 0).decode(errors="replace").strip()
        if text:
            return text
        time.sleep(0.01)
    return "unknown"


def hold_lock(lock: Path, wait: bool = False) -> int:
    """The descriptor of the lock file `lock`, opened (created) and locked exclusively, our pid
    written in it; with `wait` until its holder lets go, else Locked at once. The system
    releases the lock when its holder dies (a lock file left behind blocks no one).
    Released by `let_go`."""
    while True:
        with naming("open the lock file", lock):
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX if wait else fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise Locked(lock, holder) from None
        except OSError as error:
            os.close(fd)
            raise FileError("lock", lock, error) from None
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            os.pwrite(fd, f"{os.getpid():<{PID_WIDTH}}\n".encode(), 0)  # one write: never seen empty
            os.ftruncate(fd, PID_WIDTH + 1)
            return fd
        os.close(fd)  # the holder removed the file between our open and our lock: take the new one


def let_go(lock: Path, fd: int) -> None:
    """Release a lock from `hold_lock`: remove the lock file, close it."""
    try:
        os.unlink(lock)
    except FileNotFoundError:
        pass
    os.close(fd)


#: The lock file of a folder one process at a time writes (`holding`).
FOLDER_LOCK = ".obbcpg.lock"


@contextmanager
def holding(folder: Path):
    """The block run as the one writer of `folder` (created if need be): holding its lock file
    FOLDER_LOCK, waiting for another holder to let go first."""
    with naming("create the folder", folder):
        folder.mkdir(parents=True, exist_ok=True)
    lock = folder / FOLDER_LOCK
    fd = hold_lock(lock, wait=True)
    try:
        yield
    finally:
        let_go(lock, fd)


def check_zip(path: Path) -> None:
    """ValueError unless `path` is a whole zip archive, every member's CRC right."""
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
    except (OSError, zipfile.BadZipFile, EOFError) as error:
        raise ValueError(f"{path}: not a whole zip archive ({error})") from None
    if bad is not None:
        raise ValueError(f"{path}: member {bad} is damaged")
