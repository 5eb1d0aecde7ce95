"""The results file of a sweep: one CSV row per run, appended and fsynced as runs finish.

Rows are in the order they finished; the `run` column says which run each is. Opening
an existing file resumes it: the whole file is checked first -- its header must be this
sweep's, each row's swept values those of its run, no run twice (else ValueError, and the
file is left as it was) -- then a last line cut short by a crash is dropped, and only the
runs without a row are still to do.

One results file has one writer: a table holds an exclusive lock (flock) on the lock file
`<results>.lock` beside it from opening to `close`, and opening a file whose lock another
process holds raises TableInUse naming the file and that process. The system releases the
lock when its holder dies, so a lock file left by a killed sweep does not block the next.
"""

from __future__ import annotations

import csv
import io
import os
import signal
from pathlib import Path
from typing import Any, Iterator, Sequence

from ..core.files import Locked, hold_lock, let_go, naming


def _text(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


class TableInUse(OSError):
    """Another process holds the results file's lock (a sweep writing it)."""


def lock_path(path: Path) -> Path:
    """The lock file of a results file: `<name>.lock` beside it."""
    return path.with_name(f"{path.name}.lock")


class ResultsTable:
    """Append-only CSV of a sweep's rows; `done` holds the run numbers already in it.
    Holds the file's lock until `close` (or the end of a `with` block)."""

    def __init__(self, path: str | Path, header: Sequence[str], expected: dict[int, list[Any]]):
        """`expected[run]` = the cells a row of that run must start with (run number and swept values)."""
        self.path = Path(path)
        self.header = list(header)
        self.done: set[int] = set()
        with naming("create the folder of", self.path):
            self.path.parent.mkdir(parents=True, exist_ok=True)
        self._lock = self._acquire()
        try:
            if self.path.exists() and self.path.stat().st_size:
                self._resume(expected)
            else:
                with naming("write", self.path), self.path.open("w", newline="") as out:
                    out.write(",".join(self.header) + "\n")
                    out.flush()
                    os.fsync(out.fileno())
        except BaseException:
            self.close()
            raise

    def _acquire(self) -> int:
        """Lock the lock file (core.files.hold_lock); TableInUse naming its holder."""
        lock = lock_path(self.path)
        try:
            return hold_lock(lock)
        except Locked as held:
            raise TableInUse(f"{self.path}: another sweep is writing it (process {held.holder}, lock {lock}); "
                             f"wait for it to end or give another --out") from None

    def close(self) -> None:
        """Release the lock (and remove the lock file); the table takes no more rows."""
        if self._lock is not None:
            let_go(lock_path(self.path), self._lock)
            self._lock = None

    def __enter__(self) -> ResultsTable:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        if getattr(self, "_lock", None) is not None:
            self.close()

    def _lines(self, stream, tail: list[int]) -> Iterator[str]:
        """The complete lines of `stream` as text; the length of a last line without its newline goes to `tail`."""
        for number, raw in enumerate(stream, start=1):
            if not raw.endswith(b"\n"):
                tail.append(len(raw))
                return
            try:
                yield raw.decode()
            except UnicodeDecodeError as error:
                raise ValueError(f"{self.path}: line {number}: not UTF-8 text (byte {error.start}); not a results "
                                 f"file of this sweep -- remove it or give another --out") from None

    def _resume(self, expected: dict[int, list[Any]]) -> None:
        tail: list[int] = []
        with naming("read", self.path), self.path.open("rb") as stream:
            rows = csv.reader(self._lines(stream, tail))
            try:
                first = next(rows, None)
                if first is None and tail:
                    first = "partial"
                if first != self.header:
                    raise ValueError(f"{self.path}: was not written by this sweep (its first line is not this "
                                     f"sweep's header); remove it or give another --out")
                done = set()
                for i, row in enumerate(rows, start=2):
                    number = int(row[0]) if row and row[0].isascii() and row[0].isdigit() else -1
                    want = expected.get(number)
                    if want is None or row[: len(want)] != [_text(x) for x in want]:
                        raise ValueError(f"{self.path}: line {i} (run {row[0] if row else '?'}) does not match this "
                                         f"sweep's run; the sweep file changed since -- remove the file or give "
                                         f"another --out")
                    if number in done:
                        raise ValueError(f"{self.path}: line {i}: run {number} is in the file twice")
                    done.add(number)
            except csv.Error as error:
                raise ValueError(f"{self.path}: line {rows.line_num}: not CSV ({error}); not a results file of "
                                 f"this sweep -- remove it or give another --out") from None
        if tail:  # a row cut short by a crash: drop it, its run is redone
            with naming("drop the cut last line of", self.path), self.path.open("r+b") as out:
                out.truncate(out.seek(0, os.SEEK_END) - tail[0])
        self.done = done

    def append(self, rows: Sequence[Sequence[Any]]) -> None:
        """Write rows and fsync them, so a crash after this call loses none of them. Ctrl-C and
        SIGTERM wait until the rows are on disk: a row is counted done only once it is."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        for row in rows:
            writer.writerow([_text(x) for x in row])
        held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
        try:
            with naming("append rows to", self.path), self.path.open("a", newline="") as out:
                out.write(buffer.getvalue())
                out.flush()
                os.fsync(out.fileno())
            self.done.update(int(row[0]) for row in rows)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)


def read_rows(path: str | Path) -> list[dict[str, str]]:
    """The rows of a results file as {column: text}, sorted by run number."""
    with naming("read", path), Path(path).open(newline="") as stream:
        return sorted(csv.DictReader(stream), key=lambda row: int(row["run"]))
