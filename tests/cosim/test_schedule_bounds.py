"""A scenario's schedule is read in time linear in its size, its table bounded before the work
(cosim.scenario.MAX_SCHEDULE_VALUES), and its texts (description, labels) refused with one
line when they hold control characters."""

from __future__ import annotations

import time

import pytest

from obbcpg.core import transition
from obbcpg.cosim import scenario as scenario_module
from obbcpg.cosim.scenario import load_scenario
from obbcpg.cosim.schedule import InputSchedule

from test_scenario import GOOD, write  # noqa: E402

HEAD = GOOD[:GOOD.index("[[schedule]]")].replace("stop = 2.0", "stop = 200.0")
RECORD = GOOD[GOOD.index("[record]"):]


def _changes(n: int) -> str:
    """n reversibility requests at 0.01 s, 0.02 s, ... (each sets s_flexor and dr_flexor)."""
    return "".join(f"[[schedule]]\ntime = {k / 100}\nset = {{{{ cpg.r_flexor = {1 + k % 3} }}}}\n"
                   for k in range(1, n + 1))


def test_ten_thousand_changes_are_checked_and_looked_up_in_linear_time(fmus, tmp_path):
    s = load_scenario(write(tmp_path, HEAD + _changes(10_000) + RECORD))
    connected = {c.target.path: c.entry for c in s.connections}
    seen = {(c.point, v.path): "schedule" for c in s.schedule for v, _ in c.values}
    began = time.perf_counter()
    transition.check_in_force(list(s.schedule), s.instances, connected, seen)  # was ~4 s: quadratic
    schedule = InputSchedule(s)
    for change in s.schedule:  # was ~4 s: each at() walked every row
        schedule.at(change.point)
    assert len(s.schedule) == 10_000 and time.perf_counter() - began < 1.0


def test_a_schedule_table_past_the_bound_is_refused_while_reading(fmus, tmp_path, monkeypatch):
    monkeypatch.setattr(scenario_module, "MAX_SCHEDULE_VALUES", 20)
    changes = ("[[schedule]]\ntime = 0.5\nset = {{ obb.s_i = true }}\n"
               "[[schedule]]\ntime = 0.6\nset = {{ obb.s_j = true }}\n"
               "[[schedule]]\ntime = 0.7\nset = {{ obb.s_i = false }}\n")
    # 4 changes and the start, s_flexor and dr_flexor (GOOD's), s_i, s_j: 20 values
    assert len(InputSchedule(load_scenario(write(tmp_path, GOOD.replace("[record]", changes + "[record]"))))
               .variables) == 4
    with pytest.raises(ValueError) as refused:  # dr_i too: 25, refused at the first entry past the bound
        load_scenario(write(tmp_path, GOOD.replace("[record]", changes.replace("obb.s_i = false", "obb.dr_i = 1")
                                                   + "[record]")))
    assert str(refused.value) == (f"{tmp_path / 'scenario.toml'}: schedule: 4 changes of 5 inputs (by schedule[3]) "
                                  f"make a table of 25 values; at most 20 (fewer changes or fewer scheduled inputs)")


@pytest.mark.parametrize("where, text", [("description", "\\u001b[31mred"), ("description", "two\\nlines"),
                                         ("description", "nul\\u0000"), ("schedule[0].label", "bell\\u0007"),
                                         ("schedule[0].label", "del\\u007f"), ("schedule[0].label", "csi\\u009b")])
def test_a_control_character_in_a_description_or_label_is_refused_in_one_line(fmus, tmp_path, where, text):
    source = (GOOD.replace('description = "hexapod CPG alone, one transition"', f'description = "{text}"')
              if where == "description" else GOOD.replace('label = "3/1"', f'label = "{text}"'))
    with pytest.raises(ValueError) as refused:
        load_scenario(write(tmp_path, source))
    message = str(refused.value)
    assert message.startswith(f"{tmp_path / 'scenario.toml'}: {where}: character ") and "control character U+" in message
    assert all(ord(c) >= 32 for c in message)  # nothing raw on the terminal


def test_a_tab_is_a_printable_character(fmus, tmp_path):
    s = load_scenario(write(tmp_path, GOOD.replace('label = "3/1"', 'label = "3/1\\tmedium"')))
    assert s.schedule[0].label == "3/1\tmedium"
