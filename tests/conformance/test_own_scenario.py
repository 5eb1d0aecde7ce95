"""Checking a scenario of one's own: `obbcpg check` names the exact command that writes its
references, and after that command the check passes; after an edit of the scenario (or of
its FMUs' models) without that command, it says the references are of another version
(docs/conformance.md)."""

import shlex
import shutil

import pytest

from obbcpg.cli import main
from obbcpg.conformance import crosscheck

from conftest import SCENARIOS


def test_check_names_the_command_that_writes_the_references_and_then_passes(fmus, capsys):
    mine = SCENARIOS.parent / "mine"  # in the session's folder; its FMUs, named by model, are the session's build
    mine.mkdir()
    try:
        path = mine / "my_walk.toml"
        path.write_text((SCENARIOS / "hexapod_wave.toml").read_text().replace("stop = 20.0", "stop = 4.0"))
        assert main(["check", str(path)]) == 2
        err = capsys.readouterr().err
        command = f"obbcpg refs --update {path}"
        assert err == f"obbcpg check: {mine / 'my_walk_ref.csv'}: no reference trace for {path}; write them with " \
                      f"`{command}`\n"
        assert main(shlex.split(command)[1:]) == 0
        assert sorted(p.name for p in mine.iterdir()) == [
            "my_walk.toml", "my_walk_jacobi_noinit_ref.csv", "my_walk_jacobi_ref.csv", "my_walk_ref.csv",
            "my_walk_ref.digest", "my_walk_ref.opt"]
        assert main(["check", str(path)]) == 0
        assert capsys.readouterr().out.splitlines()[-1] == \
            "my_walk: PASS (29 of 29 signals pass): matches the Gauss-Seidel reference (the scenario's order)"
        (mine / "my_walk_ref.opt").unlink()
        assert main(["check", str(path)]) == 2
        assert capsys.readouterr().err == (f"obbcpg check: {mine / 'my_walk_ref.opt'}: no reference options file for "
                                           f"{path}; write them with `{command}`\n")
    finally:
        shutil.rmtree(mine)


@pytest.fixture
def fig3(fmus, tmp_path, capsys):
    """A copy of paper_fig3 (a schedule entry at 40 s) with its references written by `obbcpg refs`."""
    path = tmp_path / "my_fig3.toml"
    path.write_text((SCENARIOS / "paper_fig3.toml").read_text())
    assert main(["refs", "--update", str(path)]) == 0
    capsys.readouterr()
    return path


STALE = "the references were made from another version of this scenario: obbcpg refs --update {}"


def test_an_edited_schedule_time_is_named_as_stale_references(fig3, capsys):
    assert main(["check", str(fig3)]) == 0
    assert "another version" not in capsys.readouterr().out
    fig3.write_text(fig3.read_text().replace("time = 40.0", "time = 50.0"))
    assert main(["check", str(fig3)]) == 1
    out = capsys.readouterr().out
    assert out.splitlines()[-1] == "my_fig3: " + STALE.format(fig3), out


def test_comments_and_layout_do_not_make_references_stale(fig3, capsys):
    fig3.write_text("# my own copy\n" + fig3.read_text().replace("time = 40.0", "time   =   40.0   # s"))
    assert main(["check", str(fig3)]) == 0
    assert capsys.readouterr().out.splitlines() == [
        "my_fig3: PASS (10 of 10 signals pass): matches the reference (no connections: every coupling semantics "
        "gives the same traces)"]


def test_a_changed_model_is_named_too(fig3, capsys, monkeypatch):
    model = crosscheck._model
    monkeypatch.setattr(crosscheck, "_model", lambda name: {**model(name), "kind": "edited"})
    assert main(["check", str(fig3)]) == 0  # the run still meets the old traces: only the note
    assert capsys.readouterr().out.splitlines()[-1] == (
        "my_fig3: the references were made from another version of this scenario's models (its FMUs' declarations "
        f"or data files): obbcpg refs --update {fig3}")
