"""A command whose extra (or matplotlib, pillow: dependencies a user may have removed) is not
installed says, in one line, which `pip install` gives it (exit 2, before any work); the
core of the package needs none of the extras."""

import sys

import pytest

from obbcpg.cli import main

from conftest import SCENARIOS

MISSING = [
    ("matplotlib", ["paper"], "obbcpg paper: matplotlib is not installed (for the figures): pip install matplotlib"),
    ("PIL", ["gait"], "obbcpg gait: pillow is not installed (for the gait diagram): pip install pillow"),
    ("matplotlib", ["walk"], "obbcpg walk: matplotlib is not installed (for the figure): pip install matplotlib"),
    ("matplotlib", ["run", SCENARIOS / "paper_fig3.toml"],
     "obbcpg run: matplotlib is not installed (for pictures): pip install matplotlib; or give --no-plots"),
    ("matplotlib", ["animate", "x.csv"],
     "obbcpg animate: matplotlib is not installed (for animations): pip install matplotlib"),
    ("distributed", ["sweep", SCENARIOS / "sweeps" / "gait_map.toml"],
     "obbcpg sweep: dask[distributed] is not installed (for sweeps): pip install 'obbcpg[sweep]'"),
]


@pytest.mark.parametrize("module, args, line", MISSING, ids=[f"{m}-{a[0]}" for m, a, _ in MISSING])
def test_a_missing_extra_is_one_line_naming_the_pip_command(monkeypatch, capsys, tmp_path, module, args, line):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(sys.modules, module, None)  # what importlib.util.find_spec reports as not installed
    assert main([str(a) for a in args]) == 2
    captured = capsys.readouterr()
    assert captured.err == line + "\n" and captured.out == ""
    assert list(tmp_path.iterdir()) == []  # refused before any work


def test_run_without_pictures_needs_no_matplotlib(fmus, monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    assert main(["run", str(SCENARIOS / "paper_fig3.toml"), "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert "picture:" not in out and "results: results/paper_fig3/paper_fig3.csv" in out
    assert sorted(p.name for p in (tmp_path / "results" / "paper_fig3").iterdir()) == ["paper_fig3.csv"]
