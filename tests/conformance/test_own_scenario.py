"""Checking a scenario of one's own: `obbcpg check` names the exact command that writes its
references, and after that command the check passes (docs/conformance.md)."""

import shlex
import shutil

from obbcpg.cli import main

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
            "my_walk_ref.opt"]
        assert main(["check", str(path)]) == 0
        assert capsys.readouterr().out.splitlines()[-1] == \
            "my_walk: PASS (29 of 29 signals pass): matches the Gauss-Seidel reference (the scenario's order)"
        (mine / "my_walk_ref.opt").unlink()
        assert main(["check", str(path)]) == 2
        assert capsys.readouterr().err == (f"obbcpg check: {mine / 'my_walk_ref.opt'}: no reference options file for "
                                           f"{path}; write them with `{command}`\n")
    finally:
        shutil.rmtree(mine)
