"""SignalTable.fmu: piecewise-constant outputs read from resources/signal_table.json -- a
scenario's input schedule as an FMU, so that an SSP master needs no system-level
connectors (obbcpg.fmi.signal_table builds one per exported scenario).

After the step ending at t, and after initialisation (t = start), each output holds the
table's last value listed at a time <= t (times compared within a relative 1e-9): a value
listed at t_p is what a master hands on for the communication step starting at t_p.
"""

import json
from pathlib import Path

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}


class SignalTable(Fmi2Slave):
    """Outputs named in the table, each held between its listed times."""

    description = "a table of input values over time, as piecewise-constant outputs"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        table = json.loads((Path(self.resources) / "signal_table.json").read_text())
        self.names = [signal["name"] for signal in table["signals"]]
        self.times, self.rows = table["times"], table["values"]
        self._show(self.times[0], 0.0)
        for signal in table["signals"]:
            self.register_variable(TYPES[signal["type"]](signal["name"], causality=Fmi2Causality.output,
                                                         variability=Fmi2Variability.discrete))

    def _show(self, t: float, step: float) -> None:
        """Set every output to its value in force from t (s)."""
        reach = t + 1e-9 * max(abs(t), step)
        row = max([0] + [i for i, listed in enumerate(self.times) if listed <= reach])
        for name, value in zip(self.names, self.rows[row]):
            setattr(self, name, value)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._show(start_time, 0.0)

    def do_step(self, current_time, step_size):
        self._show(current_time + step_size, step_size)
        return True
