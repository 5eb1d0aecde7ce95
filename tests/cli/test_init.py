"""`obbcpg init DIR`: the folder it writes, and every DIR it refuses (one line, exit 2,
nothing written): not empty however it is spelled, a file or under one, a symbolic link or
through one; a failure midway leaves nothing."""

import os

import pytest

from obbcpg.cli import init, main


def entries(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_init_writes_the_examples_the_models_the_notebook_and_a_readme(monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(tmp_path)
    assert main(["init", "a/demo"]) == 0
    assert entries(tmp_path / "a" / "demo") == ["README.md", "models", "scenarios", "transitions.ipynb"]
    assert entries(tmp_path) == ["a"] and entries(tmp_path / "a") == ["demo"]  # no staging folder left
    out = capsys.readouterr().out.splitlines()
    assert out[:4] == ["wrote a/demo/README.md", "wrote a/demo/models/", "wrote a/demo/scenarios/",
                       "wrote a/demo/transitions.ipynb"]
    (tmp_path / "empty").mkdir()
    assert main(["init", "empty"]) == 0 and "transitions.ipynb" in entries(tmp_path / "empty")


def refused(tmp_path, capsys, folder: str) -> str:
    """The one line `obbcpg init folder` prints, run in `tmp_path`, after checking it wrote nothing."""
    before = sorted(str(p) for p in tmp_path.rglob("*"))
    assert main(["init", folder]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.splitlines()) == 1
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before
    return captured.err.rstrip("\n")


@pytest.fixture
def mine(monkeypatch, tmp_path):
    """A folder mine/ holding a README.md of the user's, the current directory its parent."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "README.md").write_text("my notes\n")
    return tmp_path / "mine"


@pytest.mark.parametrize("folder, line", [
    ("mine", "obbcpg init: mine: not empty; give a new folder"),
    ("demo2/../mine", "obbcpg init: demo2/../mine: not empty ({mine}); give a new folder"),
    ("mine/new/..", "obbcpg init: mine/new/..: not empty ({mine}); give a new folder"),
])
def test_a_folder_that_is_not_empty_is_refused_however_it_is_written(mine, capsys, folder, line):
    assert refused(mine.parent, capsys, folder) == line.format(mine=mine)
    assert (mine / "README.md").read_text() == "my notes\n"


def test_a_file_or_a_folder_under_a_file_is_refused(mine, capsys):
    (mine.parent / "FILE").write_text("")
    assert refused(mine.parent, capsys, "FILE") == "obbcpg init: FILE: not a folder; give a new folder"
    assert refused(mine.parent, capsys, "FILE/sub") == "obbcpg init: FILE/sub: FILE is not a folder; give a new folder"


def test_a_symbolic_link_or_a_path_through_one_is_refused(mine, capsys):
    root = mine.parent
    (root / "empty").mkdir()
    os.symlink("empty", root / "to_empty")
    os.symlink("nowhere", root / "dangling")
    os.symlink("mine", root / "to_mine")
    assert refused(root, capsys, "to_empty") == \
        "obbcpg init: to_empty: a symbolic link; give a folder reached without links"
    assert refused(root, capsys, "dangling") == \
        "obbcpg init: dangling: a symbolic link; give a folder reached without links"
    assert refused(root, capsys, "to_mine/new") == \
        "obbcpg init: to_mine/new: to_mine is a symbolic link; give a folder reached without links"
    assert refused(root, capsys, "dangling/new/..") == \
        "obbcpg init: dangling/new/..: dangling is a symbolic link; give a folder reached without links"


def test_a_failure_midway_leaves_nothing_not_even_the_parent_folders(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(init, "README", "{no_such_field}")  # fails after the scenarios and models are copied
    with pytest.raises(KeyError):
        init.init_folder(tmp_path / "new" / "deeper" / "demo")
    assert entries(tmp_path) == []
    (tmp_path / "empty").mkdir()
    with pytest.raises(KeyError):
        init.init_folder(tmp_path / "empty")
    assert entries(tmp_path) == ["empty"] and entries(tmp_path / "empty") == []


def test_an_empty_current_directory_is_filled_and_stays_itself(monkeypatch, tmp_path):
    (tmp_path / "here").mkdir()
    monkeypatch.chdir(tmp_path / "here")
    inode = os.stat(".").st_ino
    assert main(["init", "."]) == 0
    assert os.stat(".").st_ino == inode and os.stat(tmp_path / "here").st_ino == inode
    assert entries(tmp_path / "here") == ["README.md", "models", "scenarios", "transitions.ipynb"]
    assert entries(tmp_path) == ["here"]


def test_a_file_made_meanwhile_in_the_empty_folder_is_kept_and_nothing_else_is_left(monkeypatch, tmp_path):
    (tmp_path / "empty").mkdir()
    write = init._write_examples

    def write_then_someone_else_writes(folder):
        write(folder)
        (tmp_path / "empty" / "transitions.ipynb").write_text("theirs")

    monkeypatch.setattr(init, "_write_examples", write_then_someone_else_writes)
    with pytest.raises(FileExistsError):
        init.init_folder(tmp_path / "empty")
    assert entries(tmp_path) == ["empty"] and entries(tmp_path / "empty") == ["transitions.ipynb"]
    assert (tmp_path / "empty" / "transitions.ipynb").read_text() == "theirs"
