"""Every code block of README.md and docs/*.md runs, so no example can rot (docs/design.md,
"Code in the docs"): `python` blocks are executed, `sh` blocks run in bash, `toml` blocks
parsed, each file's blocks in order in a folder laid out as the checkout (`scenarios/`,
`models/`, the session's FMUs as `build/`). `text` blocks are output, equations or
layouts. A block after `<!-- not run: REASON -->` is skipped, the reason said. No heading
skips a level."""

import os
import re
import shutil
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

from conftest import BUILT, COMMITTED_SCENARIOS, REPO

DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
LANGUAGES = ("python", "sh", "toml", "text")
NOT_RUN = re.compile(r"<!-- not run: (\S.*) -->")


@dataclass(frozen=True)
class Block:
    line: int  #: of the opening fence
    language: str
    text: str
    not_run: str | None  #: the reason it is not run


def blocks(path: Path) -> list[Block]:
    """The fenced blocks of a Markdown file; ValueError for a block without a known
    language, an unclosed fence, or an indented code block (which names no language)."""
    lines = path.read_text().splitlines()
    out, k = [], 0
    where = path.relative_to(REPO)
    while k < len(lines):
        line = lines[k]
        if line.startswith("```"):
            language = line[3:].strip()
            if language not in LANGUAGES:
                raise ValueError(f"{where}:{k + 1}: a code block of language {language!r}; give one of {LANGUAGES}")
            end = next((j for j in range(k + 1, len(lines)) if lines[j].startswith("```")), None)
            if end is None:
                raise ValueError(f"{where}:{k + 1}: the block is never closed")
            marker = NOT_RUN.fullmatch(lines[k - 1].strip()) if k else None
            out.append(Block(k + 1, language, "\n".join(lines[k + 1:end]) + "\n", marker and marker.group(1)))
            k = end + 1
            continue
        if line.startswith("    ") and line.strip() and k and not lines[k - 1].strip():
            raise ValueError(f"{where}:{k + 1}: an indented code block; fence it with a language ({LANGUAGES})")
        k += 1
    return out


@pytest.fixture
def checkout(fmus, tmp_path, monkeypatch) -> Path:
    """A folder laid out as the checkout, the current directory, with the venv's commands on PATH."""
    (tmp_path / "build").symlink_to(BUILT)
    shutil.copytree(COMMITTED_SCENARIOS, tmp_path / "scenarios")
    shutil.copytree(REPO / "models", tmp_path / "models")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("PATH", f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    return tmp_path


def run(block: Block, namespace: dict, where: str) -> None:
    if block.language == "python":
        exec(compile(block.text, where, "exec"), namespace)
    elif block.language == "sh":
        done = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", block.text], capture_output=True, text=True,
                              timeout=300)
        assert done.returncode == 0, f"{where}: exit {done.returncode}\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"
    elif block.language == "toml":
        tomllib.loads(block.text)


@pytest.mark.parametrize("path", DOCS, ids=[str(p.relative_to(REPO)) for p in DOCS])
def test_every_code_block_runs(path, checkout):
    namespace: dict = {"__name__": "__doc_example__"}
    for block in blocks(path):
        if block.not_run is None:
            run(block, namespace, f"{path.relative_to(REPO)}:{block.line}")


def test_the_reader_refuses_blocks_it_cannot_run_and_sees_the_marker(tmp_path):
    doc = REPO / "docs" / "_probe.md"
    try:
        doc.write_text("<!-- not run: takes minutes -->\n```sh\nmake run\n```\n\n```python\nx = 1\n```\n")
        assert blocks(doc) == [Block(2, "sh", "make run\n", "takes minutes"), Block(6, "python", "x = 1\n", None)]
        for text, message in (("```\nls\n```\n", "docs/_probe.md:1: a code block of language ''"),
                              ("para\n\n    indented\n", "docs/_probe.md:3: an indented code block"),
                              ("```sh\nls\n", "docs/_probe.md:1: the block is never closed")):
            doc.write_text(text)
            with pytest.raises(ValueError, match=re.escape(message)):
                blocks(doc)
    finally:
        doc.unlink()


def test_a_failing_block_fails_the_test(checkout):
    for block in (Block(1, "sh", "obbcpg check scenarios/nothing.toml\n", None),
                  Block(1, "python", "from obbcpg import network\n", None),
                  Block(1, "toml", "a = [1,\n", None)):
        with pytest.raises((AssertionError, ImportError, tomllib.TOMLDecodeError)):
            run(block, {}, "probe")


def headings(path: Path) -> list[tuple[int, int]]:
    """(line, level) of every Markdown heading of a file, outside code blocks."""
    found, fenced = [], False
    for k, line in enumerate(path.read_text().splitlines()):
        fenced ^= line.startswith("```")
        heading = re.match(r"(#+) ", line)
        if heading and not fenced:
            found.append((k + 1, len(heading.group(1))))
    return found


@pytest.mark.parametrize("path", DOCS, ids=[str(p.relative_to(REPO)) for p in DOCS])
def test_headings_skip_no_level(path):
    levels = [(0, 0), *headings(path)]
    assert [f"{path.relative_to(REPO)}:{line}" for (_, above), (line, level) in zip(levels, levels[1:])
            if level > above + 1] == []
