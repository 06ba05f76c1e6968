"""An animation of a controller CSV: the platform and its six cables over
the static workspace (``planner animate``).

:func:`animation` builds a :class:`Movie` of the CSV's rows (a notebook
shows it as a player; ``.funcanimation()`` gives matplotlib's
:class:`~matplotlib.animation.FuncAnimation`), :func:`save`
writes one as a GIF (Pillow, which comes with matplotlib), an MP4 (needs
the ``ffmpeg`` program) or an HTML page (the frames embedded, a player with
buttons), and :func:`animate_csv` does both from a problem file and a CSV.

Real time by default: one frame every ``speed / fps`` seconds of the motion
(from t = 0, and the last row), each frame the CSV row nearest to its time,
played at ``fps`` frames per second.  The work is bounded before anything
is drawn: at most :data:`MAX_FRAMES` frames.  The memory is bounded by one
frame, not by their count: :func:`save` draws each frame, encodes it and
writes it to the file before it draws the next.
"""

from __future__ import annotations

import base64
import html
import io
import math
import os
import shutil
import struct
import tempfile
import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Optional

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..files.atomic import GUARD, atomic_write
from ..export.export import read_csv
from .common import PAIR_COLOURS, PATH_COLOUR, new_figure
from .scene import draw_scene
from ..problem.problem import load_problem

if TYPE_CHECKING:
    from ..problem.problem import Problem
    from ..robot.robot import Robot
    from matplotlib.figure import Figure

#: Most frames of one animation (80 s of motion at 25 frames per second in
#: real time; a longer motion needs ``speed`` > 1 or fewer ``fps``).
MAX_FRAMES = 2000
#: Frames per second unless told.
DEFAULT_FPS = 25
#: Largest ``fps`` accepted (a GIF counts time in 1/100 s).
MAX_FPS = 100
#: Smallest ``fps`` accepted (a frame every 100 s at most).
MIN_FPS = 0.01
#: Range of ``speed``, seconds of motion per second of animation.
MIN_SPEED, MAX_SPEED = 1e-6, 1e6
#: What :func:`save` writes, by the file's suffix.
FORMATS = (".gif", ".mp4", ".html")
#: Columns read from the CSV (the tensions ``tau_1`` .. ``tau_6`` too, when
#: present; else they are computed from the robot).
ROW_COLUMNS = ("t", "x", "y", "z", "ax", "ay", "az")
#: Palette index of a GIF frame's unchanged pixels (transparent: the frame
#: before shows through); the colours take the indices below it.
SEE_THROUGH = 255


def frame_rows(t: ArrayLike, fps: float = DEFAULT_FPS, speed: float = 1.0) -> np.ndarray:
    """The row shown in each frame.

    Parameters
    ----------
    t : array_like, shape (N,)
        The CSV's times, s, increasing, from 0.
    fps : float
        Frames per second of the animation, :data:`MIN_FPS` <= fps <= :data:`MAX_FPS`.
    speed : float
        Seconds of motion per second of animation (1: real time), from
        :data:`MIN_SPEED` to :data:`MAX_SPEED`.

    Returns
    -------
    ndarray of int, shape (F,)
        Index of the row nearest to each frame's time k speed / fps, and
        the last row; F <= :data:`MAX_FRAMES`.

    Raises
    ------
    InputError
        For a bad ``fps`` or ``speed``, or more than :data:`MAX_FRAMES`
        frames (checked before any frame is made).
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    if not (isinstance(fps, (int, float)) and MIN_FPS <= fps <= MAX_FPS):
        raise InputError(("fps",), f"must be a number of frames per second in [{MIN_FPS:g}, "
                         f"{MAX_FPS}]", fps)
    if not (isinstance(speed, (int, float)) and MIN_SPEED <= speed <= MAX_SPEED):
        raise InputError(("speed",), f"must be a number in [{MIN_SPEED:g}, {MAX_SPEED:g}] "
                         "(seconds of motion per second of animation; 1: real time)", speed)
    step = speed / fps                                      # s of motion per frame
    duration = float(t[-1] - t[0]) if len(t) else 0.0
    count = math.floor(duration / step + 1e-9) + 1
    count += (count - 1) * step < duration - 1e-9           # the last row
    if count > MAX_FRAMES:
        raise InputError(("fps",), f"{duration:.4g} s of motion at speed {speed:g} would take "
                         f"{count} frames, more than {MAX_FRAMES}: raise the speed or lower "
                         "the frames per second", fps)
    times = np.minimum(t[0] + step * np.arange(count), t[-1])
    idx = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
    nearer_left = times - t[idx - 1] <= t[idx] - times
    idx = np.where(nearer_left, idx - 1, idx) if len(t) > 1 else np.zeros(count, dtype=int)
    idx[-1] = len(t) - 1
    return idx


def animation(robot: Robot, rows: dict, fps: float = DEFAULT_FPS, speed: float = 1.0,
              dpi: float = 80) -> Movie:
    """The animation of a CSV's motion.

    Over the static scene of :func:`planner.plots.draw_scene` and the path
    (faint), each frame draws the six cables from a_i to B_i = P + b_i (the
    colour of their parallelogram, the even cable dashed; the slackest
    cable thicker), the platform through the B_i, and writes the time and
    the smallest and largest tension, naming their cables.  The scene is
    drawn once in 3D and kept as a picture; the moving parts are drawn over
    it where the same view puts them (always in front of the scene), which
    makes a frame some ten times cheaper than a 3D redraw.

    Parameters
    ----------
    robot : Robot
    rows : dict of str -> ndarray, shape (N,)
        Columns of the CSV (:func:`planner.read_csv`): t, x, y, z, ax, ay,
        az, and the tensions tau_1 .. tau_6 if present.
    fps, speed : float
        As :func:`frame_rows`.
    dpi : float
        Dots per inch: the frames are 8 x 6 inches (640 x 480 pixels at 80).

    Returns
    -------
    Movie
    """
    idx, t, p_all, p, tau = _frame_samples(robot, rows, fps, speed)
    scene, to_pixels = _scene(robot, p_all, dpi, f"speed x{speed:g}"
                              + (" (real time)" if speed == 1 else "") + f", {fps:g} frames/s")
    fig, ax = _overlay(scene, dpi)
    frames = len(idx)
    body = to_pixels((p[:, None, :] + robot.platform[None]).reshape(-1, 3)).reshape(frames, 6, 2)
    exits = to_pixels(robot.frame)
    centre = to_pixels(p)
    cables = [ax.plot([], [], color=PAIR_COLOURS[i // 2], linewidth=1.4,
                      linestyle="-" if i % 2 == 0 else (0, (4, 2)))[0] for i in range(6)]
    order = np.argsort(np.arctan2(robot.platform[:, 1], robot.platform[:, 0]))
    ring = np.r_[order, order[:1]]
    plate = ax.plot([], [], color="black", linewidth=2.0)[0]
    dot = ax.plot([], [], marker="o", color="black", markersize=4)[0]
    clock = fig.text(0.02, 0.96, "", fontsize=12, weight="bold", va="top", family="monospace")
    tension = fig.text(0.98, 0.96, "", fontsize=11, va="top", ha="right", family="monospace")

    def draw(k):
        lo, hi = int(np.argmin(tau[k])), int(np.argmax(tau[k]))
        for i, line in enumerate(cables):
            line.set_data(*np.array([exits[i], body[k, i]]).T)
            line.set_linewidth(2.8 if i == lo else 1.4)
        plate.set_data(*body[k, ring].T)
        dot.set_data([centre[k, 0]], [centre[k, 1]])
        clock.set_text(f"t = {t[k]:7.3f} s")
        tension.set_text(f"min tension τ{lo + 1} = {tau[k, lo]:.3g} N\n"
                         f"max tension τ{hi + 1} = {tau[k, hi]:.3g} N")
        return cables + [plate, dot, clock, tension]

    return Movie(fig, draw, frames, fps)


def _frame_samples(robot, rows, fps, speed) -> tuple:
    """(the rows of the frames (F,), their times (F,) s, every row's P (N, 3)
    m, the frames' P (F, 3) m, their tensions (F, 6) N: the CSV's, else the
    rigid model's); InputError for a column missing."""
    missing = [c for c in ROW_COLUMNS if c not in rows]
    if missing:
        raise InputError((missing[0],), "column missing from the CSV rows")
    idx = frame_rows(rows["t"], fps, speed)
    t = np.asarray(rows["t"], dtype=float)[idx]
    p_all = np.column_stack([rows[c] for c in ("x", "y", "z")])
    p = p_all[idx]
    if all(f"tau_{i}" in rows for i in range(1, 7)):
        tau = np.column_stack([rows[f"tau_{i}"] for i in range(1, 7)])[idx]
    else:
        tau = robot.cable_tensions(p, np.column_stack([rows[c] for c in ("ax", "ay", "az")])[idx])
    return idx, t, p_all, p, tau


def _overlay(scene, dpi):
    """The figure with the scene's picture, pixel for pixel, and the clear
    axes over it in pixels, where the moving parts are drawn."""
    height, width = scene.shape[:2]
    fig = new_figure((8.0, 6.0), dpi=dpi)
    fig.figimage(scene, 0, 0, origin="upper", zorder=-1)    # pixel for pixel, not resampled
    ax = fig.add_axes([0.0, 0.0, 1.0, 1.0])
    ax.patch.set_alpha(0.0)
    ax.set_xlim(0, width)
    ax.set_ylim(0, height)
    ax.set_axis_off()
    return fig, ax


class Movie:
    """The frames of an animation: a figure and the function that draws
    frame k on it.  A notebook shows it as a player (HTML).

    Attributes
    ----------
    figure : matplotlib.figure.Figure
    draw : callable
        ``draw(k)`` puts frame k (0 <= k < ``frames``) on the figure and
        returns the artists it changed (the same ones for every k), as
        :class:`~matplotlib.animation.FuncAnimation` wants.
    frames : int
    fps : float
    """

    def __init__(self, figure: Figure, draw: Callable, frames: int, fps: float):
        self.figure, self.draw, self.frames, self.fps = figure, draw, frames, fps

    def funcanimation(self):
        """A :class:`matplotlib.animation.FuncAnimation` of the frames."""
        from matplotlib.animation import FuncAnimation
        return FuncAnimation(self.figure, self.draw, frames=self.frames,
                             interval=1000.0 / self.fps, blit=False, repeat=True)

    def to_jshtml(self) -> str:
        """An HTML player with every frame embedded (matplotlib's player;
        the frames as :func:`save` writes them in an ``.html`` page)."""
        text = io.StringIO()
        _write_player(self, text)
        return text.getvalue()

    def _repr_html_(self) -> str:
        return self.to_jshtml()

    def save(self, path: str | os.PathLike):
        """:func:`save` of this movie."""
        return save(self, path)


def _scene(robot, p, dpi, note):
    """The static scene drawn once, with ``note`` under the clock: (RGBA
    picture (H, W, 4), a function that maps points (M, 3) to their pixels
    (M, 2) on it, origin bottom left)."""
    from mpl_toolkits.mplot3d import proj3d
    fig = new_figure((8.0, 6.0), dpi=dpi)
    fig.text(0.02, 0.91, note, fontsize=9, va="top", color="#555555")
    ax = fig.add_axes([0.0, 0.0, 1.0, 0.9], projection="3d", computed_zorder=False)
    draw_scene(ax, robot, p)
    step = max(1, len(p) // 4000)
    ax.plot(*p[::step].T, color=PATH_COLOUR, linewidth=1.0, alpha=0.6, zorder=6)
    fig.canvas.draw()
    picture = np.asarray(fig.canvas.buffer_rgba()).copy()

    def to_pixels(points):
        x, y, _ = proj3d.proj_transform(*np.asarray(points, dtype=float).T, ax.get_proj())
        return ax.transData.transform(np.c_[x, y])

    return picture, to_pixels


def save(movie: Movie, path: str | os.PathLike) -> Path:
    """Write a :class:`Movie` to ``path``, as its suffix says
    (:data:`FORMATS`): ``.gif``, ``.mp4`` (ffmpeg) or ``.html`` (a page
    with the frames embedded and a player).  Each frame is drawn once and
    written to the file before the next is drawn, so the memory is that of
    one frame whatever their count (:func:`_write_gif`,
    :func:`_write_player`).  The file appears whole or not at all (written
    beside, then renamed; inside ``with planner.files.atomic.Outputs()`` with the
    run's other files); a SIGINT or SIGTERM that ends ``planner animate``
    leaves no temporary file behind (:data:`planner.files.atomic.GUARD`).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InputError
        For another suffix, or ``.mp4`` without the ``ffmpeg`` program
        (before any frame is drawn).
    """
    path = Path(path)
    validate_format(path)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        atomic_write([(path, lambda fh: _write_gif(movie, fh))], binary=True)
    elif suffix == ".html":
        atomic_write([(path, lambda fh: _write_page(movie, fh, path.stem))])
    else:
        _write_mp4(movie, path)
    return path


def _frames(movie):
    """The frames of ``movie`` one after the other, each drawn on its
    canvas and reduced to a palette: ``P`` images, one in memory at a time.

    The figure is drawn whole once, without the artists that ``draw``
    returns (the moving parts), and kept; each frame puts that picture back
    and draws only those artists over it (blitting: the same pixels as a
    whole redraw, at some 40 % of its cost).  The palette is the first frame's 255
    colours (median cut), so that :data:`SEE_THROUGH` stays free; every
    frame takes for each pixel the nearest of them, without dithering, so
    that a pixel that does not change keeps its index from frame to frame.
    """
    from PIL import Image
    figure, canvas = movie.figure, movie.figure.canvas
    moving = movie.draw(0)
    for artist in moving:
        artist.set_visible(False)
    canvas.draw()
    still = canvas.copy_from_bbox(figure.bbox)
    for artist in moving:
        artist.set_visible(True)
    palette = None
    for k in range(movie.frames):
        canvas.restore_region(still)
        for artist in movie.draw(k):
            figure.draw_artist(artist)
        rgba = canvas.buffer_rgba()
        height, width = rgba.shape[:2]
        rgb = Image.frombuffer("RGBA", (width, height), rgba, "raw", "RGBA", 0, 1).convert("RGB")
        if palette is None:
            palette = rgb.quantize(SEE_THROUGH, method=Image.Quantize.MEDIANCUT)
        yield rgb.quantize(palette=palette, dither=Image.Dither.NONE)


def _write_gif(movie, fh) -> None:
    """Write ``movie`` to the binary file ``fh`` as a GIF89a, frame by frame.

    One colour table, the first frame's (:func:`_frames`); the first frame
    whole, each later one the smallest rectangle that holds the pixels that
    changed, the others in it transparent over the frame before (disposal
    1, "leave in place"), one transparent pixel for a frame like the one
    before.  Frame k lasts round(100 (k + 1) / fps) - round(100 k / fps)
    hundredths of a second, a GIF's unit of time, so that the whole keeps
    real time; it loops for ever.  Pillow's GIF encoder compresses each
    frame (:func:`PIL.GifImagePlugin.getdata`).
    """
    from PIL import GifImagePlugin, Image
    before = None
    for k, frame in enumerate(_frames(movie)):
        index = np.asarray(frame)
        x0 = y0 = 0
        if before is None:
            colours = bytes(frame.getpalette()[:3 * SEE_THROUGH])
            fh.write(b"GIF89a" + struct.pack("<HHBBB", index.shape[1], index.shape[0],
                                             0xF7, 0, 0)        # a table of 256 colours
                     + colours.ljust(3 * 256, b"\0")
                     + b"!\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00")   # loop for ever
            patch = index
        else:
            changed = index != before
            rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
            if len(rows):
                y0, y1, x0, x1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
                patch = np.where(changed[y0:y1, x0:x1], index[y0:y1, x0:x1],
                                 np.uint8(SEE_THROUGH))
            else:
                patch = np.full((1, 1), SEE_THROUGH, dtype=np.uint8)
        delay = round(100 * (k + 1) / movie.fps) - round(100 * k / movie.fps)
        fh.write(b"!\xf9\x04" + struct.pack("<BHBB", 0b101, delay, SEE_THROUGH, 0))
        for chunk in GifImagePlugin.getdata(Image.fromarray(patch), offset=(x0, y0)):
            fh.write(chunk)
        before = index
    fh.write(b";")


def _write_page(movie, fh, title: str) -> None:
    """Write the HTML page of ``movie`` (:func:`_write_player`, titled
    ``title``) to the text file ``fh``."""
    fh.write("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>"
             f"{html.escape(title)}</title></head><body>\n")
    _write_player(movie, fh)
    fh.write("\n</body></html>\n")


def _write_player(movie, fh) -> None:
    """Write matplotlib's HTML player of ``movie`` to the text file ``fh``,
    frame by frame: what :meth:`matplotlib.animation.Animation.to_jshtml`
    makes (its script, style and buttons; looping; a frame every 1000 /
    fps ms), each frame a PNG of :func:`_frames`' palette in a
    ``data:`` URL, written as soon as it is drawn."""
    from matplotlib._animation_data import DISPLAY_TEMPLATE, JS_INCLUDE, STYLE_INCLUDE
    head, tail = DISPLAY_TEMPLATE.split("{fill_frames}")
    keys = {"id": uuid.uuid4().hex, "Nframes": movie.frames, "interval": 1000 / movie.fps,
            "once_checked": "", "loop_checked": "checked", "reflect_checked": ""}
    fh.write(JS_INCLUDE + STYLE_INCLUDE + head.format(**keys) + "\n")
    for k, frame in enumerate(_frames(movie)):
        png = io.BytesIO()
        frame.save(png, format="PNG")
        data = base64.b64encode(png.getvalue()).decode("ascii")
        fh.write(f'  frames[{k}] = "data:image/png;base64,{data}"\n')
    fh.write(tail.format(**keys))


def _write_mp4(movie, path: Path) -> None:
    """Write ``movie`` to ``path`` as an MP4: ffmpeg encodes the frames
    (piped to it one at a time) into a scratch file in a new folder of the
    system's temporary folder, which is then copied beside ``path`` and
    renamed (:func:`planner.files.atomic.atomic_write`).  The folder and the
    scratch file are registered in :data:`planner.files.atomic.GUARD` while they
    exist, so that the command's signal handler removes them too."""
    from matplotlib.animation import FFMpegWriter
    with GUARD:                                 # made and registered as one step
        folder = tempfile.mkdtemp(prefix="planner-animate-")
        GUARD.dirs.append(folder)
    scratch = os.path.join(folder, "animation.mp4")
    GUARD.temps.add(scratch)
    try:
        writer = FFMpegWriter(fps=movie.fps)
        with writer.saving(movie.figure, scratch, movie.figure.dpi):
            for k in range(movie.frames):
                movie.draw(k)
                writer.grab_frame()

        def copy(fh):
            with open(scratch, "rb") as src:
                shutil.copyfileobj(src, fh)

        atomic_write([(path, copy)], binary=True)
    finally:
        with GUARD:
            shutil.rmtree(folder, ignore_errors=True)
            GUARD.temps.discard(scratch)
            GUARD.dirs.remove(folder)


def validate_format(path: str | os.PathLike) -> None:
    """InputError unless :func:`save` can write ``path`` here: a suffix of
    :data:`FORMATS`, and for ``.mp4`` the ``ffmpeg`` program installed."""
    from matplotlib.animation import writers
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise InputError(("path",), "the animation's file name must end in "
                         + ", ".join(FORMATS), str(path))
    if suffix == ".mp4" and not writers.is_available("ffmpeg"):
        raise InputError(("path",), "an .mp4 needs the ffmpeg program, which is not "
                         "installed: write a .gif or .html instead", str(path))


def animate_csv(problem: str | os.PathLike | Problem | Robot, csv: str | os.PathLike,
                path: Optional[str] = None,
                fps: float = DEFAULT_FPS,
                speed: float = 1.0) -> Movie | Path:
    """Animate a CSV on a problem's robot (:func:`animation`), and write it
    (:func:`save`) when ``path`` is given.

    Parameters
    ----------
    problem : str, path-like, Problem or Robot
        A problem file, a loaded problem or its robot.
    csv : str or path-like
        A controller CSV (:func:`planner.export_csv`'s format; the columns
        :data:`ROW_COLUMNS` at least).
    path : str, path-like or None
        The file to write (.gif, .mp4 or .html); None returns the animation.
    fps, speed : float
        As :func:`frame_rows`.

    Returns
    -------
    Movie or pathlib.Path
        The movie without ``path`` (a notebook shows it), else the file.
    """
    if path is not None:
        validate_format(path)
    robot: Any = problem
    if isinstance(problem, (str, os.PathLike)):
        robot = load_problem(problem).robot
    robot = getattr(robot, "robot", robot)
    rows = read_csv(csv, required=ROW_COLUMNS)
    movie = animation(robot, rows, fps=fps, speed=speed)
    return movie if path is None else save(movie, path)
