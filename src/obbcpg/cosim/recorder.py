"""What a run records, and the one CSV writer of the project (results and reference traces).

The CSV is the FMI Cross-Check style: a header `time,<names>`, one row per sample, whole
numbers for Booleans, Integers and other discrete signals, Reals as the shortest text
that reads back to the same double. A file is written whole or not at all
(`core.files.replace_atomically`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from ..core.files import replace_atomically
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
    names = tuple(names)
    stamp = repr if time_digits is None else (lambda t: f"{t:.{time_digits}g}")
    with replace_atomically(path) as out:
        out.write(",".join(("time",) + names) + "\n")
        for t, row in zip(np.asarray(time, dtype=float).tolist(), np.asarray(values, dtype=float).tolist()):
            cells = [stamp(t)]
            cells.extend(_whole(x, n) if w else repr(x) for x, w, n in zip(row, whole, names))
            out.write(",".join(cells) + "\n")
    return path


#: numpy dtype of a column by FMI type, for `Result.to_pandas`.
_DTYPES = {"Real": "float64", "Integer": "int64", "Enumeration": "int64", "Boolean": "bool"}


@dataclass(repr=False)
class Result:
    """What a run recorded: `times()` (s, one per recorded communication point) and
    `array()[r, c]`, the value of column `names[c]` (`instance.variable`) at `times()[r]`,
    in the variable's unit (modelDescription.xml); Booleans as 0/1, Integers as whole
    floats. When the run failed, only the first `rows` rows were recorded and `error`
    says why."""

    scenario: Scenario
    names: tuple[str, ...]  #: `instance.variable` of each column, in the scenario's record order
    types: tuple[str, ...]  #: the FMI type of each column: Real, Integer or Boolean
    time: np.ndarray  #: s, every row of a complete run (`times()`: the rows recorded)
    values: np.ndarray  #: room for every row of a complete run (`array()`: the rows recorded)
    rows: int = 0  #: rows recorded
    error: str | None = None
    messages: list[tuple[str, str, str]] = field(default_factory=list)  #: (instance, status, message) of the FMUs
    algorithm: str = ""  #: the master algorithm of the run (gauss-seidel, jacobi)

    def __repr__(self) -> str:
        span = f"{self.time[0]:g}..{self.times()[-1]:g} s" if self.rows else "no rows"
        state = "complete" if self.complete else f"failed: {self.error}"
        return f"<Result of {self.scenario.name}: {self.rows} rows x {len(self.names)} columns, {span}, {state}>"

    @property
    def complete(self) -> bool:
        """Whether the run reached the stop time."""
        return self.error is None

    def column(self, name: str) -> np.ndarray:
        """The recorded rows of one column, by `instance.variable` name."""
        try:
            return self.values[: self.rows, self.names.index(name)]
        except ValueError:
            raise ValueError(f"{self.scenario.path}: {name!r} was not recorded (recorded: "
                             f"{', '.join(self.names)})") from None

    def times(self) -> np.ndarray:
        """The time (s) of each recorded row."""
        return self.time[: self.rows]

    def array(self) -> np.ndarray:
        """The recorded rows as one array, rows x columns (`names`); a view, not a copy."""
        return self.values[: self.rows]

    def to_pandas(self):
        """The recorded rows as a pandas DataFrame: index `time` (s), one column per name,
        Reals as float64, Integers as int64, Booleans as bool. Needs pandas, which obbcpg
        does not install; ImportError naming the pip command without it."""
        try:
            import pandas
        except ImportError:
            raise ImportError("Result.to_pandas needs pandas, which obbcpg does not install: pip install pandas") \
                from None
        columns = {name: self.column(name).astype(_DTYPES.get(kind, "float64"))
                   for name, kind in zip(self.names, self.types)}
        return pandas.DataFrame(columns, index=pandas.Index(self.times(), name="time"))

    def write_csv(self, path: str | Path) -> Path:
        """The recorded rows as CSV in the FMI Cross-Check style (see `write_csv`); times as
        12 significant digits, the communication points they are."""
        return write_csv(path, self.names, self.time[: self.rows], self.values[: self.rows],
                         [t != "Real" for t in self.types], time_digits=12)
