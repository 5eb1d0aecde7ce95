"""What a run records, and the one CSV writer of the project (results and reference traces).

The CSV is the FMI Cross-Check style: a header `time,<names>`, one row per sample, whole
numbers for Booleans, Integers and other discrete signals, Reals as the shortest text
that reads back to the same double. A file is written to a temporary name beside it and
renamed when complete, so a reader never sees half a file.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from .system import Scenario


def _whole(value: float, name: str) -> str:
    if value != int(value):
        raise ValueError(f"{name}: discrete value {value!r} is not a whole number")
    return str(int(value))


def write_csv(path: str | Path, names: Sequence[str], time: np.ndarray, values: np.ndarray, whole: Sequence[bool],
              time_digits: int | None = None) -> Path:
    """Write samples `values[row, column]` at `time[row]` (s) to `path`; columns with `whole`
    set as whole numbers (ValueError if one is not). Times exactly, or with `time_digits`
    significant digits."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = tuple(names)
    stamp = repr if time_digits is None else (lambda t: f"{t:.{time_digits}g}")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", newline="") as out:
            out.write(",".join(("time",) + names) + "\n")
            for t, row in zip(np.asarray(time, dtype=float).tolist(), np.asarray(values, dtype=float).tolist()):
                cells = [stamp(t)]
                cells.extend(_whole(x, n) if w else repr(x) for x, w, n in zip(row, whole, names))
                out.write(",".join(cells) + "\n")
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return path


@dataclass
class Result:
    """What a run recorded: `time[r]` (s) and `values[r, c]` for the columns `names`
    (`instance.variable`); Booleans as 0/1, Integers as whole floats. When the run
    failed, only the first `rows` rows were recorded and `error` says why."""

    scenario: Scenario
    names: tuple[str, ...]
    types: tuple[str, ...]
    time: np.ndarray
    values: np.ndarray
    rows: int = 0
    error: str | None = None
    messages: list[tuple[str, str, str]] = field(default_factory=list)  #: (instance, status, message) of the FMUs

    @property
    def complete(self) -> bool:
        return self.error is None

    def column(self, name: str) -> np.ndarray:
        """The recorded rows of one column, by `instance.variable` name."""
        try:
            return self.values[: self.rows, self.names.index(name)]
        except ValueError:
            raise ValueError(f"{self.scenario.path}: {name!r} was not recorded (recorded: "
                             f"{', '.join(self.names)})") from None

    def times(self) -> np.ndarray:
        return self.time[: self.rows]

    def write_csv(self, path: str | Path) -> Path:
        """The recorded rows as CSV in the FMI Cross-Check style (see `write_csv`); times as
        12 significant digits, the communication points they are."""
        return write_csv(path, self.names, self.time[: self.rows], self.values[: self.rows],
                         [t != "Real" for t in self.types], time_digits=12)
