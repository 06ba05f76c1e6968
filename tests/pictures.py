"""Where the words of a figure are drawn: for the tests of the pictures."""

import itertools

from matplotlib.text import Text
from mpl_toolkits.mplot3d import proj3d
from mpl_toolkits.mplot3d.art3d import Text3D


def text_boxes(fig):
    """(text, Bbox in pixels) of every visible, non-empty text the package
    puts on ``fig``: the figure's texts, axes titles, ``text`` and
    ``annotate`` texts (their words only, not the leader), the texts of a 3D
    axes where the view puts them -- not the tick and axis labels and the
    legends, which matplotlib lays out itself when it draws.

    Measured without drawing the figure (its words only need the renderer's
    fonts), so checking a figure costs little more than building it."""
    renderer = fig.canvas.get_renderer()
    found = list(fig.texts)
    for ax in fig.axes:
        found += list(ax.texts) + [ax.title, ax._left_title, ax._right_title]
    out = []
    for t in found:
        if not t.get_visible() or not t.get_text().strip():
            continue
        if isinstance(t, Text3D):
            x, y, _ = proj3d.proj_transform(t._x, t._y, t._z, t.axes.get_proj())
            saved = (t._x, t._y)
            t._x, t._y = x, y
            box = Text.get_window_extent(t, renderer)
            t._x, t._y = saved
        else:
            if hasattr(t, "update_positions"):   # an annotation: its text where drawn
                t.update_positions(renderer)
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
