"""Building SignalTable.fmu (fmu_src/_signal_table/SignalTable.py): a table of values over
time as an FMU's piecewise-constant outputs, e.g. a scenario's input schedule in an SSP.

pythonfmu's builder copies its own package into the FMU from wherever `pythonfmu` was
imported; in a process that has run a pythonfmu FMU, that is the FMU's extracted (and
maybe removed) copy. So the build runs in a fresh process: `python -m obbcpg.fmi.signal_table`.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from ..paths import FMU_SRC

SCRIPT = FMU_SRC / "_signal_table" / "SignalTable.py"
TABLE = "signal_table.json"  #: the table, in the FMU's resources/
TYPES = {"Real": float, "Integer": int, "Boolean": bool}


def build_signal_table(signals: list[tuple[str, str]], times: list[float], rows: list[list], dest: Path) -> Path:
    """Build `dest` (a .fmu path): outputs `signals` ((name, FMI type) each) holding `rows[i]`
    from `times[i]` (s, increasing) until the next time."""
    for name, kind in signals:
        if kind not in TYPES or not name.isidentifier():
            raise ValueError(f"signal table: output {name!r} of type {kind!r}: need an identifier and one of "
                             f"{', '.join(TYPES)}")
    if not times or any(b < a for a, b in zip(times, times[1:])) or any(len(r) != len(signals) for r in rows):
        raise ValueError("signal table: need increasing times and one value per signal in each row")
    table = {"signals": [{"name": n, "type": k} for n, k in signals], "times": [float(t) for t in times],
             "values": [[TYPES[k](v) for v, (_, k) in zip(row, signals)] for row in rows]}
    if not SCRIPT.is_file():
        raise FileNotFoundError(f"{SCRIPT}: the SignalTable FMU's script is missing from the package; reinstall obbcpg")
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="obbcpg_table_") as tmp:
        (Path(tmp) / TABLE).write_text(json.dumps(table, indent=1) + "\n")
        done = subprocess.run([sys.executable, "-m", __name__, str(Path(tmp) / TABLE), str(dest)],
                              capture_output=True, text=True)
    if done.returncode:
        raise RuntimeError(f"building {dest} failed: {(done.stderr.strip().splitlines() or ['?'])[-1]}")
    with zipfile.ZipFile(dest) as fmu:
        if not any(name.startswith("binaries/") for name in fmu.namelist()):
            raise RuntimeError(f"{dest}: pythonfmu built no binaries")
    return dest


def _build(table: Path, dest: Path) -> None:
    from pythonfmu.builder import FmuBuilder

    FmuBuilder.build_FMU(SCRIPT, dest=dest, project_files=[table])


if __name__ == "__main__":
    _build(Path(sys.argv[1]), Path(sys.argv[2]))
