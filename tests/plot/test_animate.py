"""`obbcpg animate` and `obbcpg run --animate` draw each body kind (LegDynamics, MujocoHexapod):
the docs' commands (README.md, docs/scenarios.md, docs/physics.md) on 1 s cuts of the
shipped transitions scenarios, the still drawn alone, a progress bar on a terminal only,
bad input refused before anything is drawn."""

import io
import sys

import pytest
from PIL import Image

from obbcpg import cli
from obbcpg.plot import animate as plot_animate
from conftest import COMMITTED_SCENARIOS

#: body FMU -> the shipped scenario it walks through three gaits, and its frames' size (pixels)
BODIES = {"LegDynamics": ("hexapod_transitions", (672, 336)), "MujocoHexapod": ("mujoco_transitions", (672, 432))}
#: the default windows of a 1 s run (the start, each transition's -1.5..+3.5 s, all cut to
#: 0..1 s), a frame every half update of 0.1 s
DEFAULT_FRAMES = 3 * 20


@pytest.fixture(scope="module", params=BODIES)
def checkout(request, fmus, tmp_path_factory):
    """A folder laid out as the checkout, whose scenarios/<name>.toml is the shipped
    scenario of the body cut to 1 s (medium 3/1 at 0.4 s, tripod 1/1 at 0.7 s), after
    README.md's `obbcpg run scenarios/<name>.toml --animate` in it: (folder, name, frame size)."""
    name, size = BODIES[request.param]
    folder = tmp_path_factory.mktemp(name)
    text = (COMMITTED_SCENARIOS / f"{name}.toml").read_text()
    for old, new in (("stop = 60.0", "stop = 1.0"), ("time = 20.0", "time = 0.4"), ("time = 40.0", "time = 0.7")):
        assert old in text
        text = text.replace(old, new)
    (folder / "scenarios").mkdir()
    (folder / "scenarios" / f"{name}.toml").write_text(text)
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(folder)
        assert cli.main(["run", f"scenarios/{name}.toml", "--animate"]) == 0
    return folder, name, size


@pytest.fixture
def inside(checkout, monkeypatch):
    """The checkout as the current directory: (results folder of the run, its CSV, frame size)."""
    folder, name, size = checkout
    monkeypatch.chdir(folder)
    return folder / "results" / name, f"results/{name}/{name}.csv", size


@pytest.fixture
def drawn(monkeypatch) -> list[float]:
    """The time (s) of every frame plot.animate draws, in order."""
    times = []

    def draw(fig, replay, frame):
        times.append(frame.t)
        return original(fig, replay, frame)
    original = plot_animate.draw
    monkeypatch.setattr(plot_animate, "draw", draw)
    return times


def gif_frames(path) -> tuple[int, tuple[int, int]]:
    with Image.open(path) as image:
        assert image.format == "GIF"
        return image.n_frames, image.size


def png_size(path) -> tuple[int, int]:
    with Image.open(path) as image:
        assert image.format == "PNG"
        image.load()
        return image.size


def test_run_animate_writes_the_gif_of_the_body(inside):
    results, _, size = inside
    assert gif_frames(results / f"{results.name}.gif") == (DEFAULT_FRAMES, size)


def test_animate_of_the_docs_rewrites_the_same_gif(inside, capsys):
    """docs/physics.md's `obbcpg animate results/<name>/<name>.csv`: the frames of `run --animate`."""
    results, csv, size = inside
    gif = results / f"{results.name}.gif"
    before = gif.read_bytes()
    gif.unlink()
    assert cli.main(["animate", csv]) == 0
    assert capsys.readouterr().out == f"wrote {csv[:-4]}.gif ({len(before)} bytes)\n"
    assert gif.read_bytes() == before


def test_still_alone_draws_one_frame_and_writes_only_the_png(inside, drawn, capsys):
    """README.md's `obbcpg animate results/<name>/<name>.csv --still T` (there T = 40.55)."""
    results, csv, size = inside
    files = sorted(p.name for p in results.iterdir())
    assert cli.main(["animate", csv, "--still", "0.85"]) == 0
    still = results / f"{results.name}_still.png"
    assert capsys.readouterr().out == f"wrote {csv[:-4]}_still.png ({still.stat().st_size} bytes)\n"
    assert drawn == [0.85] and png_size(still) == size
    assert sorted(p.name for p in results.iterdir()) == sorted(files + [still.name])
    still.unlink()


def test_a_gif_option_with_the_still_writes_both(inside, drawn, tmp_path):
    _, csv, size = inside
    gif = tmp_path / "close-up.gif"
    assert cli.main(["animate", csv, "--out", str(gif), "--window", "0.3:0.6", "--frame-step", "0.1",
                     "--still", "0.45"]) == 0
    assert drawn == [0.3, 0.4, 0.5, 0.45]
    assert gif_frames(gif) == (3, size) and png_size(tmp_path / "close-up_still.png") == size


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_progress_bar_on_a_terminal_only(inside, tmp_path, monkeypatch, capsys):
    _, csv, _ = inside
    args = ["animate", csv, "--out", str(tmp_path / "a.gif"), "--window", "0.3:0.5", "--frame-step", "0.1"]
    assert cli.main(args) == 0
    assert capsys.readouterr().err == ""
    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    assert cli.main(args) == 0
    bars = terminal.getvalue()
    assert bars.startswith("\ra.gif [") and bars.endswith("] 100%  t = 0.4 s \n"), bars
    assert bars.count("\r") == 2  # one line, redrawn after each frame


@pytest.mark.parametrize("still", ["1.01", "-0.5", "nan"])
def test_a_still_outside_the_run_is_refused_before_anything_is_drawn(inside, drawn, still, capsys):
    results, csv, _ = inside
    files = sorted(results.iterdir())
    assert cli.main(["animate", csv, "--still", still]) == 2
    assert capsys.readouterr().err == f"obbcpg animate: --still {float(still):g}: outside the run of {csv}, 0..1 s\n"
    assert drawn == [] and sorted(results.iterdir()) == files


def test_a_missing_result_is_named_not_a_scenario(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["animate", "nonexist.csv"]) == 2
    assert capsys.readouterr().err == "obbcpg animate: nonexist.csv: no such result file\n"
