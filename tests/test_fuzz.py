"""Fuzzing the scenario and sweep readers and `obbcpg check --result` with generated files
(hypothesis, derandomized: the same few hundred files every run). Whatever the file, the
answer is a scenario, a sweep, a report (exit 0 or 1) or one line naming the file (exit 2):
never a traceback, never another exception, never a crash."""

import contextlib
import io
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from obbcpg import cli
from obbcpg.core.legs import load_leg_params
from obbcpg.core.network import load
from obbcpg.cosim.scenario import load_scenario
from obbcpg.fmi.declarations import load_declaration
from obbcpg.sweep.spec import MAX_RUNS, load_sweep

from conftest import BUILT, REPO, SCENARIOS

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


#: The shipped sweeps, their base named by an absolute path (the fuzzed copy lives elsewhere).
SWEEPS = {path.name: path.read_text().replace('"../hexapod_wave.toml"', f'"{SCENARIOS / "hexapod_wave.toml"}"')
          .replace('"../../models/hexapod.toml"', f'"{REPO / "models" / "hexapod.toml"}"')
          for path in sorted((SCENARIOS / "sweeps").glob("*.toml"))}
#: Values a key of a sweep file is given instead of its own.
SWEEP_VALUES = ['"x"', '""', "[]", "{}", "[1, 2]", "[[1]]", "[1, 1]", '["wave", 1]', "{ uniform = [0, 1] }",
                "{ uniform = [1, 0] }", "{ integers = [1, 5] }", "{ choice = [] }", '{ choice = ["wave"] }',
                "{ normal = [0, 1] }", "true", "-1", "0", "3", "0.5", "1e309", "nan", "100001", "1000000000000",
                "2147483648", "[" * 40 + "]" * 40, '"cpg.gait"', '"r_flexor"', '"outcomes"', '"gait_map"',
                '"../hexapod_wave.toml"', '"/dev/null"', "1979-05-27"]


def value_edits(text: str):
    """`text` with the value of one `key = value` line replaced by one of SWEEP_VALUES: every such file."""
    lines = text.splitlines()
    for n, line in enumerate(lines):
        if " = " in line and not line.startswith(("#", "description")):
            for value in SWEEP_VALUES:
                yield "\n".join(lines[:n] + [line.split(" = ")[0] + " = " + value] + lines[n + 1:]) + "\n"


def answers_with_a_sweep_or_one_line(path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            sweep = load_sweep(path)
        except ValueError as error:
            one_line_naming(error, path)
        else:
            assert 1 <= sweep.count <= MAX_RUNS


def test_the_sweep_reader_answers_every_value_of_every_key_with_a_sweep_or_one_line(fmus, tmp_path):
    path = tmp_path / "edited.toml"
    for source in SWEEPS.values():
        for text in value_edits(source):
            path.write_text(text)
            answers_with_a_sweep_or_one_line(path)


@FUZZ
@given(data=st.data())
def test_the_sweep_reader_answers_every_file_with_a_sweep_or_one_line(fmus, tmp_path, data):
    source = data.draw(st.sampled_from(sorted(SWEEPS)), label="sweep")
    path = tmp_path / "fuzz.toml"
    path.write_bytes(edited(SWEEPS[source], data).encode("utf-8", "surrogatepass"))
    answers_with_a_sweep_or_one_line(path)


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


#: Values for the model and manifest files: one of each TOML type, and awkward ones.
MODEL_VALUES = ['"x"', '"{nosuch}"', "[]", "{}", "[[1]]", '["x", 1]', "{ a = 1 }", "true", "-1", "0.5", "nan",
                "2147483648", "1979-05-27"]


@pytest.mark.parametrize("source, read", [
    ("models/hexapod.toml", lambda path: load(path)),
    ("models/legs.toml", lambda path: load_leg_params(path)),
    ("fmu_src/ObbCpg/fmu.toml", lambda path: load_declaration(path.parent, REPO)),
    ("fmu_src/LegDynamics/fmu.toml", lambda path: load_declaration(path.parent, REPO)),
])
def test_model_and_manifest_readers_answer_every_value_of_every_key_with_one_line(tmp_path, source, read):
    path = tmp_path / Path(source).name
    lines = (REPO / source).read_text().splitlines()
    seen = set()  # each key once: the first line that gives it
    for n, line in enumerate(lines):
        key = line.split(" = ")[0].strip()
        if " = " not in line or line.lstrip().startswith("#") or key in seen:
            continue
        seen.add(key)
        for value in MODEL_VALUES:
            path.write_text("\n".join(lines[:n] + [line.split(" = ")[0] + " = " + value] + lines[n + 1:]) + "\n")
            try:
                read(path)
            except ValueError as error:
                assert "\n" not in str(error) and str(tmp_path) in str(error) or "no such" in str(error), str(error)
