"""Where the words of a figure are drawn: for the tests of the pictures."""

import itertools

from matplotlib.text import Text
from mpl_toolkits.mplot3d import proj3d
from mpl_toolkits.mplot3d.art3d import Text3D


def text_boxes(fig):
    """(text, Bbox in pixels) of every visible, non-empty text of ``fig``
    that is not a tick label: the figure's texts, axes titles and labels,
    ``text`` and ``annotate`` texts (their words only, not the leader), the
    texts of a 3D axes where the view puts them, and legend entries."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    found = list(fig.texts)
    for ax in fig.axes:
        found += list(ax.texts) + [ax.title, ax._left_title, ax._right_title,
                                   ax.xaxis.label, ax.yaxis.label]
        if hasattr(ax, "zaxis"):
            found.append(ax.zaxis.label)
        legend = ax.get_legend()
        if legend is not None:
            found += legend.get_texts()
    for legend in fig.legends:
        found += legend.get_texts()
    out = []
    for t in found:
        if not t.get_visible() or not t.get_text().strip():
            continue
        if isinstance(t, Text3D):
            x, y, _ = proj3d.proj_transform(t._x, t._y, t._z, t.axes.M)
            saved = (t._x, t._y)
            t._x, t._y = x, y
            box = Text.get_window_extent(t, renderer)
            t._x, t._y = saved
        else:
            box = Text.get_window_extent(t, renderer)
        out.append((t.get_text(), box))
    return out


def overlapping_texts(fig, slack=0.5):
    """Pairs of texts of ``fig`` whose boxes overlap by more than ``slack``
    pixels both ways: [(text, text, (dx, dy))]."""
    bad = []
    for (a, ba), (b, bb) in itertools.combinations(text_boxes(fig), 2):
        dx = min(ba.x1, bb.x1) - max(ba.x0, bb.x0)
        dy = min(ba.y1, bb.y1) - max(ba.y0, bb.y0)
        if dx > slack and dy > slack:
            bad.append((a, b, (round(dx, 1), round(dy, 1))))
    return bad
