"""Reading the project's TOML files and naming OS errors: every problem is one line that
names the file (and, for an OS error, the operation).

`read_toml` serves every TOML file (scenario, sweep, network, leg parameters, FMU
manifest): a missing file, a folder, a file over MAX_TOML_BYTES, text that is not UTF-8,
bad TOML and tables or arrays nested deeper than MAX_TOML_DEPTH are a ValueError of one
line. `FileError` is an OSError whose text says what was being done to which file; code
that writes wraps its OS errors in one with `naming`.
"""

from __future__ import annotations

import errno as _errno
import tomllib
from contextlib import contextmanager
from pathlib import Path
from typing import Any

#: Largest TOML file read (bytes): the largest shipped one is a few KiB.
MAX_TOML_BYTES = 4 * 2**20
#: Deepest nesting of tables and arrays in a TOML file (the shipped files need at most 5).
MAX_TOML_DEPTH = 16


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
