"""Pictures read at a glance (issue 13): no two words of a figure on top of
each other; the workspace figure names Sigma and the interference planes
(what it draws of them: tests/test_plots_workspace.py)."""

import pytest
from matplotlib.figure import Figure

from planner.plots import plot_plan, plot_workspace
from planner.robot.workspace import interference_planes

from pictures import overlapping_texts, text_boxes
from test_plots import circle, general, sec7, with_spike


@pytest.mark.parametrize("layout", ["sec7", "general"])
def test_no_words_overlap_on_the_plan_figure(layout):
    robot = sec7() if layout == "sec7" else general()
    s = circle(periods=1.0, rate=100.0)
    fig = plot_plan(robot, with_spike(s, 50))          # violated rows and labels too
    assert isinstance(fig, Figure)                     # no path: the figure
    words = [w for w, _ in text_boxes(fig)]
    assert {"a1", "a4", "A*12", "start = end"} <= set(words)     # 3D labels are counted
    assert overlapping_texts(fig) == []


@pytest.mark.parametrize("layout, sigma", [
    ("sec7", "quadric Σ (constraint singularity): plane Π, counted twice"),
    ("general", "quadric Σ (constraint singularity, det A' = 0): horizontal sections below Π")])
def test_the_workspace_figure_names_sigma_and_the_interference_planes(layout, sigma):
    robot = sec7() if layout == "sec7" else general()
    fig = plot_workspace(robot, samples=2000)
    assert isinstance(fig, Figure)
    assert overlapping_texts(fig) == []
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert sigma in legend
    planes = sum(pl.is_plane for pl in interference_planes(robot))
    assert any(t.startswith(f"interference planes Ω_ik (Eq. 29, cables i, k coplanar): "
                            f"{planes} traces") for t in legend)


def test_the_overlap_check_finds_words_on_top_of_each_other():
    from planner.plots import new_figure
    fig = new_figure((3, 2))
    ax = fig.add_subplot(projection="3d")
    ax.text(0, 0, 0, "here")
    ax.text(0, 0, 0, "there")
    fig.text(0.1, 0.1, "apart")
    assert [(a, b) for a, b, _ in overlapping_texts(fig)] == [("here", "there")]
