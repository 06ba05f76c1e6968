"""The plan figure: it is written, it leaves matplotlib's state alone, and the
margins it draws never hide a violation."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import planner
from planner.feasibility.trajectory import Samples
from planner.feasibility.verify import verify

TEMPLATES = Path(planner.__file__).parent / "templates"
PNG = b"\x89PNG\r\n\x1a\n"


def sec7():
    return planner.Robot.from_yaml(TEMPLATES / "robot_sec7.yaml")


def general():
    return planner.Robot.from_yaml(TEMPLATES / "robot_general.yaml")


def circle(periods=3.0, rate=1000.0, c=(0.0, 0.0, -1.2), radius=0.6, depth=1.2):
    """p = c + R (cos wt, sin wt, 0), w = sqrt(g / depth), with analytic v, a, j."""
    c = np.asarray(c, dtype=float)
    w = np.sqrt(9.81 / depth)
    t = np.arange(0.0, periods * 2 * np.pi / w, 1.0 / rate)
    ct, st, z = np.cos(w * t), np.sin(w * t), np.zeros_like(t)
    p = c + radius * np.c_[ct, st, z]
    return Samples(t, p, radius * w * np.c_[-st, ct, z], -w ** 2 * (p - c),
                   radius * w ** 3 * np.c_[st, -ct, z])


def with_spike(samples, k, acceleration=(0.0, 0.0, -200.0)):
    """The samples with one acceleration replaced (a free fall and more)."""
    a = samples.a.copy()
    a[k] = acceleration
    return Samples(samples.t, samples.p, samples.v, a, samples.j)


def test_the_circle_is_feasible_and_leaves_the_static_workspace():
    from planner.robot.workspace import in_static_workspace
    robot, s = sec7(), circle(rate=200.0)
    assert verify(robot, s.t, s.p, s.a, v=s.v, jerk=s.j).feasible
    assert not in_static_workspace(robot, s.p).any()


# ------------------------------------------------------------------ files
@pytest.mark.parametrize("layout", ["sec7", "general"])
def test_plot_plan_writes_a_png(layout, tmp_path):
    import matplotlib
    from planner.plots import plot_plan
    backend = matplotlib.get_backend()
    if layout == "sec7":
        robot, s = sec7(), circle(periods=1.0, rate=500.0)
    else:
        robot = general()
        s = circle(periods=1.0, rate=500.0, c=robot.home, radius=0.15, depth=0.6)
    out = plot_plan(robot, s, tmp_path / "sub" / "plan.png", title=f"test {layout}")
    data = Path(out).read_bytes()
    assert data[:8] == PNG and len(data) > 100_000
    assert matplotlib.get_backend() == backend


def test_plot_plan_writes_into_a_binary_file():
    import io
    from planner.plots import plot_plan
    fh = io.BytesIO()
    assert plot_plan(sec7(), circle(periods=0.5, rate=200.0), fh) is fh
    assert fh.getvalue()[:8] == PNG


def test_plot_plan_of_an_infeasible_motion_without_winch_or_limits(tmp_path):
    from planner.plots import plot_plan
    frame, platform = planner.triangle_hexagon_layout(1.2, 0.7)
    robot = planner.Robot(frame, platform, 2.0)        # no winch, tension (0, inf)
    s = with_spike(circle(periods=1.0, rate=300.0, c=(0, 0, -1.0), radius=0.3, depth=1.0), 50)
    out = plot_plan(robot, s, tmp_path / "bad.png")
    assert Path(out).read_bytes()[:8] == PNG


def test_plot_plan_leaves_pyplot_and_the_backend_alone(tmp_path):
    """In a fresh interpreter with a backend chosen by the caller."""
    code = (
        "import sys, matplotlib\n"
        "matplotlib.use('svg')\n"
        "import planner\n"
        "from planner.plots import plot_plan\n"
        "sys.path.insert(0, {tests!r})\n"
        "from test_plots import circle, sec7\n"
        "plot_plan(sec7(), circle(periods=0.5, rate=200.0), {out!r})\n"
        "assert matplotlib.get_backend() == 'svg', matplotlib.get_backend()\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
    ).format(tests=str(Path(__file__).parent), out=str(tmp_path / "p.png"))
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "p.png").read_bytes()[:8] == PNG


# ------------------------------------------------------------- drawing bits
class _Recorder:
    """Stands in for an axes: keeps what plot() was given."""

    def __init__(self):
        self.lines = []

    def plot(self, *xyz, **kw):
        self.lines.append((np.column_stack(xyz), kw["color"]))


def test_the_path_is_red_exactly_where_it_leaves_the_static_workspace():
    from planner.plots.plan import INSIDE_COLOUR, OUTSIDE_COLOUR, PATH_POINTS, draw_path
    from planner.robot.workspace import in_static_workspace
    robot = sec7()
    # A circle through the SEW and out of it, long enough to be thinned.
    s = circle(periods=2.0, rate=3000.0, c=(0.2, 0.0, -1.2), radius=0.25)
    outside = ~in_static_workspace(robot, s.p)
    assert 0.1 < outside.mean() < 0.9 and len(s.t) > PATH_POINTS
    rec = _Recorder()
    draw_path(rec, s.p, outside, zorder=1)
    (inner, c_in), (outer, c_out) = rec.lines
    assert (c_in, c_out) == (INSIDE_COLOUR, OUTSIDE_COLOUR)
    dark = inner[~np.isnan(inner[:, 0])]
    assert in_static_workspace(robot, dark).all()
    # Every drawn red segment touches an outside point.
    seg = ~np.isnan(outer[:-1, 0]) & ~np.isnan(outer[1:, 0])
    ends = (~in_static_workspace(robot, outer[:-1][seg])
            | ~in_static_workspace(robot, outer[1:][seg]))
    assert ends.all()
    # Every outside sample is within a thinning step of the red line.
    red = outer[~np.isnan(outer[:, 0])]
    step = np.max(np.linalg.norm(np.diff(s.p, axis=0), axis=1)) * (len(s.t) // PATH_POINTS + 1)
    far = [np.min(np.linalg.norm(red - q, axis=1)) for q in s.p[outside][::50]]
    assert max(far) <= step
