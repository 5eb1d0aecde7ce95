"""SignalTable.fmu, the table player of an SSP package's schedule, in both flavours: each
output holds its value from its listed time on; the table in fmu.toml is checked entry by
entry before anything is built (the native FMU compiles it in and trusts it)."""

import math
import re

import pytest
from fmpy import simulate_fmu

from obbcpg.fmi.declarations import MAX_TABLE_ROWS, load_declaration
from obbcpg.fmi.native.build import compiler
from obbcpg.fmi.signal_table import build_signal_table, table_folder, table_manifest

SIGNALS = [("x", "Real", "a Real"), ("n", "Integer", "an Integer"), ("b", "Boolean", "a Boolean")]
ROWS = [[0.5, 0, False], [1.5, -9, True], [2.5, 4, True]]


@pytest.mark.parametrize("flavour", ["python", "native-fmi2", "native-fmi3"])
def test_each_flavour_outputs_each_value_from_its_time_on(tmp_path, flavour):
    if flavour != "python" and compiler() is None:
        pytest.skip("no C compiler")
    fmu = build_signal_table(SIGNALS, [0.0, 2.0, 3.0], ROWS, tmp_path / "SignalTable.fmu", flavour)
    out = simulate_fmu(str(fmu), stop_time=4.0, output_interval=0.5, output=["x", "n", "b"])
    assert list(out["time"]) == [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]
    assert list(out["x"]) == [0.5] * 4 + [1.5] * 2 + [2.5] * 3
    assert list(out["n"]) == [0] * 4 + [-9] * 2 + [4] * 3
    assert list(out["b"]) == [False] * 4 + [True] * 5


def test_a_value_listed_between_two_points_shows_after_the_step_that_reaches_it(tmp_path):
    table = load_declaration(table_folder(SIGNALS, [0.0, 1.3, 1.3], ROWS, tmp_path)).table
    assert [table.row_at(t, 0.25) for t in (1.25, 1.3 - 1e-10, 1.5)] == [0, 2, 2]  # same time twice: the later row


def _load(tmp_path, times, rows, signals=SIGNALS):
    return load_declaration(table_folder(signals, times, rows, tmp_path))


GOOD = [0.5, 0, False]


@pytest.mark.parametrize("times, second, message", [
    ([0.0, math.nan], GOOD, "table.time[1]: nan is not a finite Real"),
    ([0.0, 1.0], [math.inf, 0, False], "table.x[1]: inf is not a finite Real"),
    ([1.0, 0.5], GOOD, "table.time[1]: 0.5 s is before the time before it (1.0 s)"),
    ([0.0, 1.0], [0.5, 2**31, False], "table.n[1]: 2147483648 is not an Integer in -2147483648..2147483647"),
    ([0.0, 1.0], [0.5, -2**31 - 1, False], "table.n[1]: -2147483649 is not an Integer in -2147483648..2147483647"),
    ([0.0, 1.0], [0.5, 1.5, False], "table.n[1]: 1.5 is not an Integer in -2147483648..2147483647"),
    ([0.0, 1.0], [0.5, 0, 1], "table.b[1]: 1 is not a Boolean (true or false)"),
    ([0.0, 1.0], [True, 0, False], "table.x[1]: True is not a number"),
])
def test_every_entry_of_the_table_is_checked(tmp_path, times, second, message):
    with pytest.raises(ValueError, match="^" + re.escape(f"signal table: {message}") + "$"):
        _load(tmp_path, times, [GOOD, second])  # named by the entry, not by a temporary file


def test_both_sides_of_the_limits_are_kept(tmp_path):
    table = _load(tmp_path, [0.0, 0.0], [[-1e308, -2**31, False], [1e308, 2**31 - 1, True]]).table
    assert table.rows == ((-1e308, -2**31, False), (1e308, 2**31 - 1, True))
    signal = [("x", "Real", "")]
    assert len(_load(tmp_path, [0.0] * MAX_TABLE_ROWS, [[0.0]] * MAX_TABLE_ROWS, signal).table.times) == MAX_TABLE_ROWS
    with pytest.raises(ValueError, match=rf"table.time: needs a list of 1 to {MAX_TABLE_ROWS} times"):
        _load(tmp_path, [0.0] * (MAX_TABLE_ROWS + 1), [[0.0]] * (MAX_TABLE_ROWS + 1), signal)


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('"b" = [false]', '"b" = [false]\n"c" = [1]'), "column 'c' is no output of the table"),
    (lambda t: t.replace('"b" = [false]', ""), "no column 'b'"),
    (lambda t: t.replace('"n" = [0]', '"n" = [0, 1]'), "table.n: has 2 entries; time has 1"),
    (lambda t: t.replace('causality = "output"', 'causality = "input"', 1), "x: check is for outputs only"),
    (lambda t: t[:t.index("[table]")], "a signal table needs a \\[table\\]"),
])
def test_a_hand_edited_manifest_is_refused_naming_the_entry(tmp_path, edit, message):
    folder = table_folder(SIGNALS, [0.0], [ROWS[0]], tmp_path)
    (folder / "fmu.toml").write_text(edit((folder / "fmu.toml").read_text()))
    with pytest.raises(ValueError, match=message):
        load_declaration(folder, folder)


@pytest.mark.parametrize("signals", [[("obb.dr_j", "Integer", "")], [("gait", "String", "")]])
def test_a_signal_that_is_no_identifier_or_a_string_is_refused(signals):
    with pytest.raises(ValueError, match=f"output '{signals[0][0]}' of type '{signals[0][1]}'"):
        table_manifest(signals, [0.0], [[1]])
