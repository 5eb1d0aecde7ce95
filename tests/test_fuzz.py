"""Fuzzing the scenario reader and `obbcpg check --result` with generated files (hypothesis,
derandomized: the same few hundred files every run). Whatever the file, the answer is a
scenario, a report (exit 0 or 1) or one line naming the file (exit 2): never a traceback,
never another exception, never a crash."""

import contextlib
import io
import warnings
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from obbcpg import cli
from obbcpg.cosim.scenario import load_scenario

from conftest import BUILT, SCENARIOS

FUZZ = settings(max_examples=300, derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

#: Pieces of scenario syntax and awkward values the edits insert.
TOKENS = ["=", "[", "]", "[[", "]]", "{", "}", ",", '"', "'", ".", "*", "->", "#", "\n", " ", "\x00", "\ufeff",
          "[experiment]", "[[schedule]]", "[record]", "[instances.x]", "time = ", "set = ", "stop = ", "step = ",
          "cpg.", "legs.", "obb.", "r_flexor", "s_flexor", "update_period", "interval = ", "variables = ",
          "1e309", "-1e309", "nan", "inf", "-0.0", "0", "1e-300", "2147483648", "-2147483649", "4294967297",
          "99999999999999999999999", "true", "false", '"ObbCpg"', '"../build/ObbCpg.fmu"', '"/dev/null"', '"."', "é", "\udc80"]


def edited(text: str, data) -> str:
    """`text` with a few generated edits: insert a token or text, delete or repeat a stretch."""
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        at = data.draw(st.integers(0, len(text)), label="at")
        kind = data.draw(st.sampled_from(["token", "text", "delete", "repeat", "number"]), label="kind")
        if kind == "token":
            text = text[:at] + data.draw(st.sampled_from(TOKENS)) + text[at:]
        elif kind == "text":
            text = text[:at] + data.draw(st.text(max_size=12)) + text[at:]
        elif kind == "number":
            value = data.draw(st.one_of(st.integers(-2**65, 2**65), st.floats(allow_nan=True, allow_infinity=True)))
            text = text[:at] + repr(value) + text[at:]
        else:
            length = data.draw(st.integers(1, 40))
            piece = text[at:at + length]
            text = text[:at] + (piece * 2 if kind == "repeat" else "") + text[at + length:]
    return text


def one_line_naming(error: Exception, path: Path) -> None:
    message = str(error)
    assert "\n" not in message.strip() and str(path) in message, message


SOURCES = sorted(SCENARIOS.glob("*.toml"))


@FUZZ
@given(data=st.data())
def test_the_scenario_reader_answers_every_file_with_a_scenario_or_one_line(fmus, tmp_path, data):
    source = data.draw(st.sampled_from(SOURCES), label="scenario")
    text = edited(source.read_text(), data)
    path = tmp_path / "fuzz.toml"
    raw = data.draw(st.booleans(), label="raw bytes")
    path.write_bytes(data.draw(st.binary(max_size=64)) + text.encode("utf-8", "surrogatepass") if raw else
                     text.encode("utf-8", "surrogatepass"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # unconnected-input warnings are fine
        try:
            load_scenario(path)
        except ValueError as error:
            one_line_naming(error, path)


#: Small reference traces: the result files are edits of these.
CHECKED = [SCENARIOS / f"{name}.toml" for name in ("paper_fig3", "paper_fig2a", "quadruped_walk_trot")]


def csv_edited(text: str, data) -> str:
    """A result CSV with generated damage: edits, cells replaced, rows dropped or cut."""
    lines = text.splitlines(keepends=True)
    kind = data.draw(st.sampled_from(["edits", "cell", "drop", "cut", "header"]), label="damage")
    if kind == "edits":
        return edited(text, data)
    row = data.draw(st.integers(0, len(lines) - 1), label="row")
    if kind == "drop":
        del lines[row: row + data.draw(st.integers(1, 5))]
    elif kind == "cut":
        lines = lines[:row] + [lines[row][: data.draw(st.integers(0, len(lines[row])))]]
    else:
        cells = lines[row].rstrip("\n").split(",") if kind == "cell" else lines[0].rstrip("\n").split(",")
        column = data.draw(st.integers(0, len(cells) - 1), label="column")
        cells[column] = data.draw(st.one_of(st.sampled_from(TOKENS), st.text(max_size=8),
                                            st.floats().map(repr), st.integers(-2**64, 2**64).map(str)))
        lines[row if kind == "cell" else 0] = ",".join(cells) + "\n"
    return "".join(lines)


@FUZZ
@given(data=st.data())
def test_check_answers_every_result_file_with_a_verdict_or_one_line(tmp_path, data):
    scenario = data.draw(st.sampled_from(CHECKED), label="scenario")
    reference = scenario.with_name(f"{scenario.stem}_ref.csv").read_text()
    path = tmp_path / "result.csv"
    path.write_bytes(csv_edited(reference, data).encode("utf-8", "surrogatepass"))
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(["check", str(scenario), "--result", str(path)])
    assert code in (0, 1, 2)
    if code == 2:
        assert err.getvalue().count("\n") == 1 and str(path) in err.getvalue(), err.getvalue()
    else:
        assert f"{scenario.stem}: {'PASS' if code == 0 else 'FAIL'}" in out.getvalue()
