"""SignalTable.fmu: outputs that play the [table] of its fmu.toml (fmi.declarations) --
a scenario's input schedule as an FMU, so that an SSP master needs no system-level
connectors (obbcpg.fmi.signal_table builds one per exported scenario).

After the step ending at t, and after initialisation (t = start), each output holds the
table's last value listed at a time <= t (times compared within a relative 1e-9): a value
listed at t_p is what a master hands on for the communication step starting at t_p.
"""

from obbcpg.fmi import pythonfmu2


class SignalTable(pythonfmu2.PythonFmu2Slave):
    """Outputs named in the table, each held between its listed times."""

    def start(self):
        self.row = self.declaration.table.row_at(self.start_time)

    def advance(self, t, h):  # t and h checked by Slave.step (finite, the instance's time, h > 0)
        row = self.declaration.table.row_at(t + h, h)
        if row == self.row:
            return False
        self.row = row
        return None

    def publish(self):
        for v, value in zip(self.declaration.variables, self.declaration.table.rows[self.row]):
            setattr(self, v.name, value)

    def model_state(self):
        return self.row

    def restore_model(self, state):
        if type(state) is not int or not 0 <= state < len(self.declaration.table.times):
            raise ValueError(f"row {state!r}: not a row of this table (0..{len(self.declaration.table.times) - 1})")
        self.row = state
