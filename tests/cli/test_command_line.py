"""What the commands print at their edges: help a user can read (no internal names, no
installation paths), a wrong option answered with the command's own usage, a refusal before
any output, an OS error as one line naming the operation, the path and the reason."""

import pytest

from obbcpg.cli import main
from obbcpg.paths import MODELS


def test_refs_help_speaks_to_a_user_not_of_internal_names(capsys):
    with pytest.raises(SystemExit):
        main(["refs", "--help"])
    out = capsys.readouterr().out
    assert "obbcpg refs --update scenarios/NAME.toml" in out and "docs/conformance.md" in out
    for internal in ("core.legs", "LegModel", "MujocoBody", "simulate(", "crosscheck", "exact=True", "K(n)"):
        assert internal not in out, internal


def test_walk_names_the_package_s_files_not_where_they_are_installed(capsys, tmp_path):
    with pytest.raises(SystemExit):
        main(["walk", "--help"])
    help_text = capsys.readouterr().out
    assert str(MODELS) not in help_text and "the package's models/legs.toml" in " ".join(help_text.split())
    assert main(["walk", "wave", "--updates", "20", "--out", str(tmp_path / "walk.png")]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert str(MODELS) not in first
    assert first.startswith("hexapod (the package's models/hexapod.toml) walking legs of the package's models/legs.toml")


def test_an_unknown_option_gets_the_command_s_usage(capsys):
    with pytest.raises(SystemExit) as stopped:
        main(["run", "x.toml", "--frobnicate"])
    err = capsys.readouterr().err
    assert stopped.value.code == 2
    assert err.startswith("usage: obbcpg run ") and err.endswith("obbcpg run: error: unrecognized arguments: --frobnicate\n")


def test_paper_refuses_an_out_that_is_a_file_before_printing(capsys, tmp_path):
    (tmp_path / "README.md").write_text("mine\n")
    assert main(["paper", "--out", str(tmp_path / "README.md")]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == f"obbcpg paper: --out {tmp_path / 'README.md'}: not a folder; give the folder to write the results into\n"


def test_a_build_folder_that_cannot_be_made_is_one_line_naming_it(capsys, monkeypatch, tmp_path):
    monkeypatch.delenv("OBBCPG_BUILD_DIR")  # --build-dir sets it (for this process): conftest's is put back
    (tmp_path / "FILE").write_text("")
    assert main(["build", "ObbCpg", "--flavour", "python", "--build-dir", str(tmp_path / "FILE" / "build")]) == 1
    assert capsys.readouterr().err == \
        f"obbcpg build: cannot create the build folder {tmp_path / 'FILE' / 'build'}: Not a directory (ENOTDIR)\n"
    assert main(["build", "ObbCpg", "--build-dir", "/proc/nope"]) == 1
    assert capsys.readouterr().err == \
        "obbcpg build: cannot create the build folder /proc/nope: No such file or directory (ENOENT)\n"
