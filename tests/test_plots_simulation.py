"""The figures of an elastic simulation (planner.plots.simulation), drawn from
a SimResult made by hand: slack spans shaded once where events overlap, snap
loads off scale, an angle unit that fits, one label for two equal cables."""

import numpy as np

from planner.simulate import Case, SimResult, SlackEvent, plot_simulation

from test_plots import sec7


def hand_made(tensions, slack, rpy_deg):
    """A SimResult of N rows over 1 s with the given tensions (N, 6), slack
    events and roll, pitch, yaw (N, 3) in degrees; planned tensions 10 N."""
    robot = sec7()
    n = len(tensions)
    t = np.linspace(0.0, 1.0, n)
    error = np.full(n, 1e-4)
    figures = {"max_error": 1e-4, "max_error_time": 0.5, "mean_error": 1e-4,
               "max_tilt": 1e-6, "max_rotation": 1e-6, "min_tension": float(tensions.min())}
    return SimResult(t=t, p=np.zeros((n, 3)), p_plan=np.zeros((n, 3)), error=error,
                     quaternion=np.tile([1.0, 0, 0, 0], (n, 1)), rpy=np.radians(rpy_deg),
                     tilt=np.zeros(n), angular_velocity=np.zeros((n, 3)), tensions=tensions,
                     tensions_plan=np.full((n, 6), 10.0), min_tension=tensions.min(axis=1),
                     energy=np.zeros(n), slack=slack, tolerance=0.01, ok=not slack,
                     message="", case=Case.of(robot), figures=figures)


def test_overlapping_slack_events_are_shaded_once_and_snap_loads_go_off_scale():
    n = 101
    tensions = np.full((n, 6), 10.0)
    tensions[:, 1] = np.linspace(5.0, 15.0, n)          # cable 2 apart from cable 1
    tensions[60, 4] = 100.0                               # a snap load, 10 x the plan
    slack = [SlackEvent(3, 0.10, 0.30), SlackEvent(4, 0.20, 0.40), SlackEvent(5, 0.70, 0.80)]
    fig = plot_simulation(hand_made(tensions, slack, np.zeros((n, 3))))
    ax = fig.axes[2]
    spans = sorted((round(p.get_x(), 9), round(p.get_x() + p.get_width(), 9))
                   for p in ax.patches)                   # axvspan: data x, axes y
    assert spans == [(0.1, 0.4), (0.7, 0.8)]             # [0.1, 0.3] u [0.2, 0.4], [0.7, 0.8]
    assert ax.get_ylim()[1] == 3 * 10.0                  # the planned range stays readable
    title = ax.get_title(loc="left")
    assert "3 slack event(s)" in title and "peaks up to 100 N off scale" in title
    labels = [t.get_text() for t in ax.texts]
    assert "cables 3 = 4" in labels and "cable 1" in labels and "cable 2" in labels
    assert "cables 5 = 6" not in labels                  # cable 5's snap load sets them apart


def test_small_angles_get_a_unit_that_fits():
    n = 11
    rpy = np.zeros((n, 3))
    rpy[:, 0] = np.linspace(0.0, 5e-5, n)                # degrees: below 1e-4
    fig = plot_simulation(hand_made(np.full((n, 6), 10.0), [], rpy))
    ax = fig.axes[1]
    assert ax.get_ylabel() == "angle (microdegrees)"
    assert np.isclose(max(ax.lines[0].get_ydata()), 50.0)   # 5e-5 deg = 50 microdegrees
    title = fig.axes[2].get_title(loc="left")
    assert "no cable went slack" in title and "off scale" not in title
