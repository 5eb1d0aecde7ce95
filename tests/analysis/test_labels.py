"""The labels of the gait summaries and their pictures: gait names that agree with their duty,
the gait map's panels in the sweep file's order, the physics map's fall panel when nothing
fell, the physics table's width."""

from fractions import Fraction

import pytest

from obbcpg.analysis.measures import gait_name, gait_names, network_gait
from obbcpg.analysis.physics import TABLE_WIDTH, PhysicsReport, format_physics
from obbcpg.core.network import load
from obbcpg.paths import HEXAPOD
from obbcpg.plot import sweep as plot_sweep

NET = load(HEXAPOD)


def preset_gait(preset: str, r: dict, updates: int = 120):
    return network_gait(NET, NET.reversibilities(r), NET.preset(preset).potentials, updates)


def test_a_preset_s_groups_at_another_duty_are_named_for_the_groups_only():
    names = gait_names(NET)
    assert gait_name(preset_gait("tripod", {"flexor": 1, "extensor": 1}), names) == "tripod"
    slow = preset_gait("tripod", {"flexor": 6, "extensor": 1})  # the tripod's groups, feet down 6/7 of the time
    assert set(slow.duty.values()) == {Fraction(6, 7)}
    assert gait_name(slow, names) == "tripod groups"
    assert gait_name(preset_gait("wave", {"flexor": 5, "extensor": 1}), names) == "wave"


def captured(monkeypatch):
    figures = []
    monkeypatch.setattr(plot_sweep, "save_figure", lambda fig, path: figures.append(fig) or path)
    return figures


def row(run, **cells):
    base = {"run": str(run), "status": "ok", "s0.mean_speed": "0.05", "s0.gait": "wave", "s0.duty": "5/6",
            "s0.cost_of_transport": "3.1", "s0.min_margin": "0.01", "s0.fell_at": ""}
    return base | cells


def test_gait_map_panels_follow_the_sweep_file_not_the_alphabet(monkeypatch, tmp_path):
    figures = captured(monkeypatch)
    presets = ["wave", "medium", "tetrapod", "tripod"]  # scenarios/sweeps/gait_map.toml's order
    rows = [row(n, **{"cpg.gait": g, "cpg.r_flexor": "1", "cpg.update_period": "0.1"}) for n, g in enumerate(presets)]
    plot_sweep.plot_gait_map(list(reversed(rows)), "cpg.update_period", "cpg.r_flexor", "cpg.gait", tmp_path / "m.png")
    titles = [ax.get_title() for ax in figures[0].axes if ax.get_title()]
    assert titles == [f"cpg.gait = {g}" for g in presets]


@pytest.mark.parametrize("fell, colour_bars", [("", 3), ("4.5", 4)])
def test_the_fall_panel_has_a_colour_bar_only_when_a_run_fell(monkeypatch, tmp_path, fell, colour_bars):
    figures = captured(monkeypatch)
    rows = [row(n, **{"cpg.r_flexor": str(r), "cpg.update_period": "0.1", "s0.fell_at": fell if r == 2 else ""})
            for n, r in enumerate((1, 2))]
    plot_sweep.plot_physics_map(rows, "cpg.update_period", "cpg.r_flexor", tmp_path / "p.png")
    axes = figures[0].axes
    titles = [ax.get_title() for ax in axes]
    assert len(axes) == 4 + colour_bars
    assert ("fell at (s): no run fell" in titles) == (fell == "")


def test_the_physics_tables_fit_a_terminal_and_keep_every_number():
    widest = [("L1", "L3", "R2"), ("L2", "R1", "R3"), ("L1", "L3", "R2"), ("L1", "R2", "R3"), ("L3", "R1", "R2"),
              ("L1", "L2", "R3")]  # a hexapod's cycle of 6 updates, 3 legs in the air in each
    report = PhysicsReport("medium 3/1", 0.8333, 0.7512, (6, widest), (6, widest[::-1]), 0.9123, 0.0356, 0.01234,
                           -0.52, 0.123, 0.234, 41.25, -0.01438, 3.05, 12.34)
    text = format_physics([report] * 3)
    assert max(len(line) for line in text.splitlines()) <= TABLE_WIDTH
    for number in ("0.833", "0.751", "91.2 %", "0.0356", "12.34", "-0.52", "0.123", "0.234", "at 41.25 s", "-14.38",
                   "3.05", "12.34", "6 upd: {L1,L3,R2}", "6 upd: {L1,L2,R3}"):
        assert number in text
