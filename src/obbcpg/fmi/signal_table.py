"""Building SignalTable.fmu (fmu_src/_signal_table/SignalTable.py): a table of values over
time as an FMU's piecewise-constant outputs, e.g. a scenario's input schedule in an SSP."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from ..paths import FMU_SRC

SCRIPT = FMU_SRC / "_signal_table" / "SignalTable.py"
TABLE = "signal_table.json"  #: the table, in the FMU's resources/
TYPES = ("Real", "Integer", "Boolean")


def build_signal_table(signals: list[tuple[str, str]], times: list[float], rows: list[list], dest: Path) -> Path:
    """Build `dest` (a .fmu path): outputs `signals` ((name, FMI type) each) holding `rows[i]`
    from `times[i]` (s, increasing) until the next time."""
    from pythonfmu.builder import FmuBuilder

    for name, kind in signals:
        if kind not in TYPES or not name.isidentifier():
            raise ValueError(f"signal table: output {name!r} of type {kind!r}: need an identifier and one of "
                             f"{', '.join(TYPES)}")
    if not times or any(b < a for a, b in zip(times, times[1:])) or any(len(r) != len(signals) for r in rows):
        raise ValueError("signal table: need increasing times and one value per signal in each row")
    table = {"signals": [{"name": n, "type": k} for n, k in signals], "times": [float(t) for t in times],
             "values": [[(float if k == "Real" else int if k == "Integer" else bool)(v)
                         for v, (_, k) in zip(row, signals)] for row in rows]}
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="obbcpg_table_") as tmp:
        (Path(tmp) / TABLE).write_text(json.dumps(table, indent=1) + "\n")
        return Path(FmuBuilder.build_FMU(SCRIPT, dest=dest, project_files=[Path(tmp) / TABLE]))
