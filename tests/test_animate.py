"""planner animate (issue 13): frames decimated from the CSV in real time,
a bounded frame count, GIF/HTML written whole, bad input exit 2; the
frames streamed to the file (memory bounded by one frame), no temporary
file left by SIGTERM ("hostile inputs, round 3")."""

import base64
import io
import os
import re
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image, ImageSequence

import planner
from planner.plots.animate import MAX_FRAMES, _frames, animate_csv, frame_rows
from planner.files.atomic import GUARD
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


def test_the_gif_and_html_frames_are_the_drawn_frames_in_real_time(tmp_path):
    """Frame k of the GIF (a rectangle of what changed over the frame
    before) and of the page shows exactly the drawn frame k in the first
    frame's 255 colours, close to the drawing; a frame like the one before
    is kept; the GIF's hundredths of a second add up to real time."""
    coarse = tmp_path / "coarse.csv"                      # a row every 0.1 s: frames repeat
    planner.export_csv(planner.load_problem(REPO / PROBLEM).robot, rest_to_rest(), coarse,
                       rate=10.0, simulate=False)
    movie = animate_csv(REPO / PROBLEM, coarse, fps=30)
    rows = frame_rows(planner.read_csv(coarse)["t"], fps=30)
    assert len(rows) == movie.frames == 19 and rows[0] == rows[1]
    want = [np.asarray(frame.convert("RGB")) for frame in _frames(movie)]
    canvas = movie.figure.canvas
    for k in (0, movie.frames - 1):                      # as a whole redraw, in 255 colours
        movie.draw(k)
        canvas.draw()
        drawn = np.asarray(canvas.buffer_rgba())[..., :3].astype(int)
        assert np.abs(want[k] - drawn).mean() < 4
    assert np.array_equal(want[0], want[1])              # the same row twice
    with Image.open(movie.save(tmp_path / "a.gif")) as im:
        assert im.n_frames == movie.frames
        durations = []
        for k, frame in enumerate(ImageSequence.Iterator(im)):
            assert np.array_equal(np.asarray(frame.convert("RGB")), want[k]), k
            durations.append(frame.info["duration"])
    assert set(durations) == {30, 40} and sum(durations) == 10 * round(100 * 19 / 30)
    page = movie.save(tmp_path / "a.html").read_text()
    frames = re.findall(r'frames\[(\d+)\] = "data:image/png;base64,([^"]+)"', page)
    assert [int(k) for k, _ in frames] == list(range(movie.frames))
    for k, data in frames:
        with Image.open(io.BytesIO(base64.b64decode(data))) as png:
            assert np.array_equal(np.asarray(png.convert("RGB")), want[int(k)]), k
    assert f"new Array({movie.frames})" in page and "{id}" not in page
    assert re.search(r"new Animation\(frames, img_id, slider_id, 33\.33+\d*,", page)


def command(*args):
    """``python -m planner *args`` as a command line."""
    return [sys.executable, "-m", "planner", *map(str, args)]


@pytest.fixture
def fake_ffmpeg(tmp_path):
    """An ``ffmpeg`` that reads the frames piped to it and writes how many
    bytes they made to its output file (the last argument)."""
    folder = tmp_path / "bin"
    folder.mkdir()
    script = folder / "ffmpeg"
    script.write_text(f"#!{sys.executable}\n" + textwrap.dedent("""\
        import sys
        with open(sys.argv[-1], "w") as out:
            out.write("fake mp4\\n")
            out.flush()
            size = 0
            while chunk := sys.stdin.buffer.read(1 << 16):
                size += len(chunk)
            out.write(f"{size} bytes\\n")
        """))
    script.chmod(0o755)
    return script


def test_an_mp4_goes_through_a_scratch_folder_that_is_removed(tmp_path, csv, fake_ffmpeg,
                                                               monkeypatch):
    """ffmpeg gets every frame through its pipe and writes a scratch file in
    a folder of the system's temporary folder, registered in GUARD (for the
    signal handler) while it exists and removed after the copy."""
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    before = (set(GUARD.temps), list(GUARD.dirs))
    with matplotlib.rc_context({"animation.ffmpeg_path": str(fake_ffmpeg)}):
        out = animate_csv(REPO / PROBLEM, csv, tmp_path / "a.mp4", fps=5)
    assert out.read_text() == f"fake mp4\n{4 * 640 * 480 * 4} bytes\n"   # 4 RGBA frames
    assert os.listdir(scratch) == []
    assert (GUARD.temps, GUARD.dirs) == before


@pytest.mark.parametrize("name", ["a.gif", "a.html", "a.mp4"])
def test_sigterm_while_animating_exits_130_and_leaves_no_file(tmp_path, csv, fake_ffmpeg,
                                                               name):
    """SIGTERM once the frames are being written (a non-empty temporary
    file beside the target, or ffmpeg's scratch file): exit 130, one line,
    nothing left beside the target or in the system's temporary folder."""
    scratch, out = tmp_path / "tmp", tmp_path / "out"
    scratch.mkdir()
    out.mkdir()
    env = {**os.environ, "TMPDIR": str(scratch), "MPLBACKEND": "Agg",
           "PATH": f"{fake_ffmpeg.parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    proc = subprocess.Popen(command("animate", REPO / PROBLEM, csv, "-o", out / name,
                                    "--fps", 100, "--speed", 0.05),   # 1201 frames
                            cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not any(f.stat().st_size for d in (scratch, out) for f in d.rglob("*")
                      if f.is_file()):
            assert proc.poll() is None, proc.stderr.read()
            assert time.monotonic() < deadline, "no frame written in 120 s"
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert err == "planner: interrupted (SIGTERM): nothing written\n"
    assert sorted(os.listdir(out)) == [] and sorted(os.listdir(scratch)) == []


def peak_rss_mb(args, cwd) -> float:
    """Peak resident memory, MB, of ``python -m planner *args`` (exit 0)."""
    proc = subprocess.Popen(command(*args), cwd=cwd, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env={**os.environ, "MPLBACKEND": "Agg"})
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    assert proc.returncode == 0, args
    return usage.ru_maxrss / 1024.0


@pytest.mark.parametrize("suffix", [".gif", ".html"])
def test_the_memory_does_not_grow_with_the_frames(tmp_path, csv, suffix):
    """11 frames and 301 frames take the same peak memory (each frame is
    written before the next is drawn; keeping them took 1.2 MB a frame for
    a GIF, 0.5 MB for a page)."""
    peaks, outs = {}, {}
    for speed, frames in ((6.0, 11), (0.2, 301)):
        outs[frames] = tmp_path / f"{frames}{suffix}"
        peaks[frames] = peak_rss_mb(["animate", REPO / PROBLEM, csv, "-o", outs[frames],
                                     "--fps", 100, "--speed", speed], tmp_path)
    assert peaks[301] - peaks[11] < 25, peaks
    for frames, out in outs.items():
        if suffix == ".gif":
            with Image.open(out) as im:
                assert im.n_frames == frames      # a frame like the one before included
        else:
            assert out.read_text().count("data:image/png;base64") == frames
