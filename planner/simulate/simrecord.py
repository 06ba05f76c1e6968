"""What an elastic simulation keeps of its run while it streams.

:mod:`planner.simulate` integrates a CSV window by window; these reducers
take each window's rows (and integration steps) and keep, in memory that
does not grow with the file,

- :class:`Figures`: the headline figures (largest tracking error and when,
  mean error, largest tilt and rotation, tension extremes row by row and
  step by step, the first row off the tolerance), exactly as a pass over
  the whole run would find them (the first occurrence of every extreme);
- :class:`SlackRuns`: the runs of steps where a cable holds no tension,
  joined across windows;
- :class:`Series`: the per-row curves a plot draws -- every row while the
  run has at most :data:`SERIES_ROWS` rows, else per-bin min/max envelopes
  of :data:`SERIES_BINS` bins (two points a bin: its minimum at the bin's
  first row time, its maximum at its last row time, each column on its
  own), a few megabytes whatever the length.
"""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

#: Longest run (rows) whose curves are kept row by row (about 0.2 kB a row
#: and case): beyond, :class:`Series` keeps envelopes.
SERIES_ROWS = 200_000

#: Bins of the envelope of a longer run.
SERIES_BINS = 5_000


def bin_rows(rows: int) -> int:
    """Rows a bin of :class:`Series` holds for a run of ``rows`` rows: 1
    (every row) up to :data:`SERIES_ROWS`, else enough for
    :data:`SERIES_BINS` bins."""
    return 1 if rows <= SERIES_ROWS else int(math.ceil(rows / SERIES_BINS))


class Series:
    """Per-row columns of a run, kept whole or as min/max envelopes.

    Parameters
    ----------
    rows : int
        Rows the run will have.
    width : int
        Columns of every block added.
    """

    def __init__(self, rows: int, width: int):
        self.bin = bin_rows(rows)
        self.rows, self.width, self.filled = rows, width, 0
        if self.bin == 1:
            self.t, self.data = np.empty(rows), np.empty((rows, width))
        else:
            self.t_parts: list[np.ndarray] = []
            self.parts: list[np.ndarray] = []
            self.rest_t, self.rest = np.empty(0), np.empty((0, width))

    def add(self, t: np.ndarray, block: np.ndarray) -> None:
        """The next rows: times ``t`` (R,), s, and values ``block`` (R, width)."""
        if self.bin == 1:
            self.t[self.filled:self.filled + len(t)] = t
            self.data[self.filled:self.filled + len(t)] = block
        else:
            t, block = np.concatenate([self.rest_t, t]), np.concatenate([self.rest, block])
            n = len(t) // self.bin * self.bin
            if n:
                self._envelope(t[:n], block[:n])
            self.rest_t, self.rest = t[n:], block[n:]
        self.filled += len(t) if self.bin == 1 else 0

    def _envelope(self, t, block) -> None:
        """Two points per bin of ``self.bin`` rows (the last bin may be short)."""
        starts = np.arange(0, len(t), self.bin)
        out_t = np.empty(2 * len(starts))
        out_t[0::2], out_t[1::2] = t[starts], t[np.minimum(starts + self.bin, len(t)) - 1]
        out = np.empty((2 * len(starts), self.width))
        out[0::2] = np.minimum.reduceat(block, starts, axis=0)
        out[1::2] = np.maximum.reduceat(block, starts, axis=0)
        self.t_parts.append(out_t)
        self.parts.append(out)

    def cut(self) -> None:
        """End the run at the rows added so far (a run stopped early)."""
        if self.bin == 1:                       # envelopes end where their rows do
            self.rows = self.filled

    def finish(self) -> tuple:
        """(t (M,), values (M, width)): every row, or the envelopes."""
        if self.bin == 1:
            if self.filled != self.rows:
                raise RuntimeError(f"{self.filled} rows recorded of {self.rows}")
            return self.t[:self.rows], self.data[:self.rows]
        if len(self.rest_t):
            self._envelope(self.rest_t, self.rest)
            self.rest_t, self.rest = np.empty(0), np.empty((0, self.width))
        return np.concatenate(self.t_parts), np.concatenate(self.parts)


class Figures:
    """The headline figures of one case, row by row and step by step.

    Every extreme keeps its first occurrence (as :func:`numpy.argmax` of
    the whole run would).  Read :attr:`values` at the end.
    """

    def __init__(self, tolerance: float):
        self.tolerance = tolerance
        self.values: dict[str, Any] = {
            "max_error": -math.inf, "max_error_time": math.nan, "mean_error": 0.0,
            "max_tilt": -math.inf, "start_tilt": math.nan,
            "max_rotation": -math.inf, "max_abs_rpy": [-math.inf] * 3,
            "min_tension": math.inf, "min_tension_time": math.nan,
            "min_tension_cable": 0, "max_tension": -math.inf,
            "max_tension_deviation": -math.inf}
        self.rows, self.error_sum = 0, 0.0
        # (t, error) of the first row off the tolerance
        self.first_out: Optional[tuple[float, float]] = None
        self.step_low = (math.inf, 0, math.nan)    # (N, cable 1..6, t) over every step
        self.step_high = (-math.inf, 0, math.nan)

    def add_rows(self, t: np.ndarray, error: np.ndarray, tilt: np.ndarray, rotation: np.ndarray,
                 rpy: np.ndarray, tension: np.ndarray, tension_plan: np.ndarray) -> None:
        """The next rows: t (R,) s, error (R,) m, tilt and rotation (R,) rad,
        rpy (R, 3) rad, the simulated and planned tensions (R, 6) N."""
        v = self.values
        if self.rows == 0:
            v["start_tilt"] = float(tilt[0])
        self.rows += len(t)
        self.error_sum += float(np.sum(error))
        v["mean_error"] = self.error_sum / self.rows
        k = int(np.argmax(error))
        if error[k] > v["max_error"]:
            v["max_error"], v["max_error_time"] = float(error[k]), float(t[k])
        if self.first_out is None:
            out = np.flatnonzero(error > self.tolerance)
            if len(out):
                self.first_out = (float(t[out[0]]), float(error[out[0]]))
        v["max_tilt"] = max(v["max_tilt"], float(np.max(tilt)))
        v["max_rotation"] = max(v["max_rotation"], float(np.max(rotation)))
        v["max_abs_rpy"] = np.maximum(v["max_abs_rpy"], np.max(np.abs(rpy), axis=0)).tolist()
        low = tension.min(axis=1)
        i = int(np.argmin(low))
        if low[i] < v["min_tension"]:
            v["min_tension"], v["min_tension_time"] = float(low[i]), float(t[i])
            v["min_tension_cable"] = int(np.argmin(tension[i])) + 1
        v["max_tension"] = max(v["max_tension"], float(tension.max()))
        v["max_tension_deviation"] = max(v["max_tension_deviation"],
                                         float(np.max(np.abs(tension - tension_plan))))

    def add_steps(self, times: np.ndarray, tension: np.ndarray) -> None:
        """The tensions (S, 6), N, at the next integration steps ``times`` (S,), s."""
        j = np.unravel_index(np.argmin(tension), tension.shape)
        if tension[j] < self.step_low[0]:
            self.step_low = (float(tension[j]), int(j[1]) + 1, float(times[j[0]]))
        j = np.unravel_index(np.argmax(tension), tension.shape)
        if tension[j] > self.step_high[0]:
            self.step_high = (float(tension[j]), int(j[1]) + 1, float(times[j[0]]))


class SlackRuns:
    """Runs of steps where a cable's tension is <= a threshold, across windows.

    Parameters
    ----------
    threshold : float
        N.
    """

    def __init__(self, threshold: float):
        self.threshold = threshold
        self.open: list[Optional[float]] = [None] * 6  # start time of a run still open, per cable
        self.events: list[tuple[int, Optional[float], float]] = []  # (cable 1..6, start, end)
        self.last_time = math.nan

    def add(self, times: np.ndarray, tension: np.ndarray) -> None:
        """The tensions (S, 6), N, at the next steps ``times`` (S,), s."""
        slack = tension <= self.threshold
        for i in np.flatnonzero(slack.any(axis=0) | np.array([o is not None for o in self.open])):
            before = np.int8(self.open[i] is not None)
            edges = np.diff(np.concatenate([[before], slack[:, i].astype(np.int8)]))
            for j in np.flatnonzero(edges):
                if edges[j] > 0:
                    self.open[i] = float(times[j])
                else:
                    self.events.append((int(i) + 1, self.open[i], float(times[j])))
                    self.open[i] = None
        if len(times):
            self.last_time = float(times[-1])

    def finish(self) -> list:
        """(cable, start, end) of every run in time order (then by cable);
        a run open at the end ends at the last step."""
        for i, start in enumerate(self.open):
            if start is not None:
                self.events.append((i + 1, start, self.last_time))
                self.open[i] = None
        return sorted(self.events, key=lambda e: (e[1], e[0]))
