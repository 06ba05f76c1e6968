"""What the figures share (planner.plots.common): the direct labels."""

import numpy as np


def test_direct_labels_are_spread_apart():
    from planner.plots.common import spread
    y = np.array([0.5, 0.51, 0.52, 0.99, 1.0, 0.0])
    out = spread(y, 0.05, 0.0, 1.0)
    s = np.sort(out)
    assert np.all(np.diff(s) >= 0.05 - 1e-12) and s[0] >= 0.0 and s[-1] <= 1.0
    assert np.argsort(out).tolist() == np.argsort(y, kind="stable").tolist()
