"""The results file of a sweep: one CSV row per run, appended and fsynced as runs finish.

Rows are in the order they finished; the `run` column says which run each is. Opening
an existing file resumes it: its header must be this sweep's, the swept values of each
row must be those of its run (else the sweep file changed: ValueError), a last line cut
short by a crash is dropped, and only the runs without a row are still to do.
"""

from __future__ import annotations

import csv
import io
import os
import signal
from pathlib import Path
from typing import Any, Sequence


def _text(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


class ResultsTable:
    """Append-only CSV of a sweep's rows; `done` holds the run numbers already in it."""

    def __init__(self, path: str | Path, header: Sequence[str], expected: dict[int, list[Any]]):
        """`expected[run]` = the cells a row of that run must start with (run number and swept values)."""
        self.path = Path(path)
        self.header = list(header)
        self.done: set[int] = set()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists() and self.path.stat().st_size:
            self._resume(expected)
        else:
            with self.path.open("w", newline="") as out:
                out.write(",".join(self.header) + "\n")
                out.flush()
                os.fsync(out.fileno())

    def _resume(self, expected: dict[int, list[Any]]) -> None:
        raw = self.path.read_bytes()
        complete = raw[: raw.rfind(b"\n") + 1]
        if len(complete) != len(raw):  # a row cut short: drop it, its run is redone
            with self.path.open("r+b") as out:
                out.truncate(len(complete))
        lines = list(csv.reader(io.StringIO(complete.decode())))
        if not lines or lines[0] != self.header:
            raise ValueError(f"{self.path}: was written by another sweep (its header differs); remove it or "
                             f"give another --out")
        for i, row in enumerate(lines[1:], start=2):
            number = int(row[0]) if row and row[0].isdigit() else -1
            want = expected.get(number)
            if want is None or row[: len(want)] != [_text(x) for x in want]:
                raise ValueError(f"{self.path}: line {i} (run {row[0] if row else '?'}) does not match this sweep's "
                                 f"run; the sweep file changed since -- remove the file or give another --out")
            if number in self.done:
                raise ValueError(f"{self.path}: line {i}: run {number} is in the file twice")
            self.done.add(number)

    def append(self, rows: Sequence[Sequence[Any]]) -> None:
        """Write rows and fsync them, so a crash after this call loses none of them. Ctrl-C and
        SIGTERM wait until the rows are on disk: a row is counted done only once it is."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        for row in rows:
            writer.writerow([_text(x) for x in row])
        held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
        try:
            with self.path.open("a", newline="") as out:
                out.write(buffer.getvalue())
                out.flush()
                os.fsync(out.fileno())
            self.done.update(int(row[0]) for row in rows)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)


def read_rows(path: str | Path) -> list[dict[str, str]]:
    """The rows of a results file as {column: text}, sorted by run number."""
    with Path(path).open(newline="") as stream:
        return sorted(csv.DictReader(stream), key=lambda row: int(row["run"]))
