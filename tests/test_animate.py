"""planner animate (issue 13): frames decimated from the CSV in real time,
a bounded frame count, GIF/HTML written whole, bad input exit 2."""

import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

import planner
from planner.animate import MAX_FRAMES, animate_csv, frame_rows
from planner.cli import main
from planner.errors import InputError

from test_notebooks import PROBLEM, rest_to_rest

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def csv(tmp_path_factory):
    out = tmp_path_factory.mktemp("anim") / "move.csv"
    planner.export_csv(planner.load_problem(REPO / PROBLEM).robot, rest_to_rest(), out,
                       rate=100.0, simulate=False)
    return out


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_frames_are_the_rows_nearest_to_real_time():
    t = np.arange(0, 101) / 100.0                        # 1 s at 100 Hz
    idx = frame_rows(t, fps=25, speed=1.0)
    assert np.array_equal(idx, np.arange(0, 101, 4))      # every 40 ms: 26 frames
    idx = frame_rows(t, fps=10, speed=2.0)                 # 0.2 s of motion per frame
    assert np.array_equal(idx, [0, 20, 40, 60, 80, 100])
    idx = frame_rows(t[:96], fps=10, speed=1.0)            # the last row ends it
    assert np.array_equal(idx, [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 95])
    idx = frame_rows(t, fps=30)                            # 1/30 s: nearest rows
    assert np.array_equal(idx, np.round(np.arange(31) * 100 / 30).astype(int))


def test_the_frame_count_is_bounded_before_any_frame_is_made():
    t = np.arange(0, 10_001) / 100.0                     # 100 s
    with pytest.raises(InputError, match=f"2501 frames, more than {MAX_FRAMES}"):
        frame_rows(t, fps=25)
    assert len(frame_rows(t, fps=25, speed=2.0)) == 1251
    for fps, speed in ((0, 1), (float("nan"), 1), (500, 1), (25, 0), (25, float("inf")),
                       (1e-308, 1), (25, 1e-308), (25, 1e308), (25, float("nan"))):
        with pytest.raises(InputError):
            frame_rows(t, fps=fps, speed=speed)


def test_a_tiny_gif_has_one_frame_per_step_at_real_time(tmp_path, csv):
    out = animate_csv(REPO / PROBLEM, csv, tmp_path / "a.gif", fps=5)
    with Image.open(out) as im:
        assert im.n_frames == 4                            # t = 0, 0.2, 0.4 and the last row 0.6
        assert im.info["duration"] == 200                  # ms per frame: real time
        assert im.size == (640, 480)
    movie = animate_csv(REPO / PROBLEM, csv, fps=5)        # no path: the movie itself
    assert movie.frames == 4 and movie.figure.canvas.__class__.__name__ == "FigureCanvasAgg"
    movie.draw(3)
    words = " ".join(t.get_text() for t in movie.figure.texts)
    rows = planner.read_csv(csv)
    tau = np.column_stack([rows[f"tau_{i}"] for i in range(1, 7)])[-1]
    assert f"t =   {rows['t'][-1]:.3f} s" in words
    assert f"min tension τ{np.argmin(tau) + 1} = {tau.min():.3g} N" in words


def test_the_command_writes_a_gif_and_an_html_page(tmp_path, csv):
    res = run("animate", REPO / PROBLEM, csv, "-o", tmp_path / "out" / "a.gif", "--fps", 5)
    assert res.exit_code == 0, res.stderr
    assert "4 frames at 5 frames/s" in res.stdout
    with Image.open(tmp_path / "out" / "a.gif") as im:
        assert im.n_frames == 4
    res = run("animate", REPO / PROBLEM, csv, "-o", tmp_path / "a.html", "--fps", 2,
              "--speed", 3)
    assert res.exit_code == 0, res.stderr
    page = (tmp_path / "a.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and page.count("data:image/png;base64") == 2


@pytest.mark.parametrize("args, words", [
    (["-o", "{tmp}/a.png"], "--output = '{tmp}/a.png': the animation's file name must end in"),
    (["-o", "-"], "--output = '-': an animation cannot go to stdout"),
    (["-o", "{tmp}/a.gif", "--fps", "0"], "--fps = 0.0: must be a number of frames"),
    (["-o", "{tmp}/a.gif", "--speed", "1e-4"], "more than 2000: raise the speed"),
    (["-o", "{tmp}/a.gif", "--speed", "nan"], "--speed = nan: must be a number in"),
    (["-o", "{tmp}/no/such/a.gif"], "does not exist"),
    (["-o", "{csv}"], "must end in .gif, .mp4, .html"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, csv, args, words):
    args = [a.format(tmp=tmp_path, csv=csv) for a in args]
    before = sorted(os.listdir(tmp_path))
    res = run("animate", REPO / PROBLEM, csv, *args)
    assert res.exit_code == 2, res.stderr
    line = res.stderr.strip()
    assert "\n" not in line and words.format(tmp=tmp_path, csv=csv) in line, line
    assert sorted(os.listdir(tmp_path)) == before


def test_a_missing_csv_or_an_mp4_without_ffmpeg_exits_2(tmp_path, csv):
    res = run("animate", REPO / PROBLEM, tmp_path / "none.csv", "-o", tmp_path / "a.gif")
    assert res.exit_code == 2 and "none.csv" in res.stderr and "\n" not in res.stderr.strip()
    from matplotlib.animation import writers
    if writers.is_available("ffmpeg"):
        pytest.skip("ffmpeg is installed here")
    res = run("animate", REPO / PROBLEM, csv, "-o", tmp_path / "a.mp4")
    assert res.exit_code == 2
    assert "an .mp4 needs the ffmpeg program" in res.stderr
    assert not (tmp_path / "a.mp4").exists()
