"""What a simulation found: its slack events, its :class:`SimResult` and the
verdict (ok and the one-paragraph message) of one case."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .case import Case
from .simrecord import Figures

#: Slack events listed in :meth:`SimResult.summary` (``--json``), the first
#: ones; ``slack_event_count`` gives them all.
SUMMARY_SLACK_EVENTS = 100


def _duration(seconds: float) -> str:
    return f"{1e3 * seconds:.3g} ms" if seconds < 1 else f"{seconds:.3g} s"


@dataclass
class SlackEvent:
    """A cable without tension from ``start`` to ``end``.

    Attributes
    ----------
    cable : int
        1..6, the user's cable numbering.
    start, end : float
        s; ``end`` is the first step with tension again (or the end of the
        simulation).
    """

    cable: int
    start: float
    end: float

    @property
    def duration(self) -> float:
        """s."""
        return self.end - self.start

    def describe(self) -> str:
        return (f"cable {self.cable} went slack at t = {self.start:.4f} s "
                f"for {_duration(self.duration)}")


@dataclass
class SimResult:
    """What :func:`simulate` found, sampled at the CSV's rows.

    The series (``t`` to ``energy``) hold every row of a run of up to
    :data:`planner.simulate.simrecord.SERIES_ROWS` rows; a longer run keeps per-bin
    min/max envelopes of them instead (``bin_rows`` rows a bin, two points
    a bin: each column's minimum at the bin's first row time, its maximum at
    its last, :class:`planner.simulate.simrecord.Series`), so N is then about
    2 x :data:`~planner.simulate.simrecord.SERIES_BINS`.  ``figures``, the
    verdict and :meth:`summary` are exact either way (computed while the
    run streams).

    Attributes
    ----------
    t : (N,) s
    p : (N, 3) m, simulated position of P (the point the plan moves)
    p_plan : (N, 3) m, the CSV's positions
    error : (N,) m, |p - p_plan|
    quaternion : (N, 4) attitude (w, x, y, z), body to world; the plan's is
        the identity
    rpy : (N, 3) rad, roll, pitch, yaw (ZYX) w.r.t. the planned orientation
    tilt : (N,) rad, angle between the platform's z axis and the vertical
    angular_velocity : (N, 3) rad/s, body frame
    tensions : (N, 6) N, simulated cable tensions
    tensions_plan : (N, 6) N, the CSV's (rigid-cable) tensions
    min_tension : (N,) N, smallest simulated tension at each row
    energy : (N,) J, kinetic + gravitational + elastic energy (conserved
        only with damping 0 and fixed winches)
    slack : list of SlackEvent, found at every integration step
    tolerance : float, m
    ok : bool, no slack event and ``error`` <= ``tolerance`` throughout
    message : str, one paragraph: when and which cable went slack, when the
        platform left the plan, or how well it tracked
    case : Case, the model parameters
    settings : dict, the integration settings: ``dt`` (s), ``substeps``
        (steps per row), ``omega_axial``, ``omega_max`` (rad/s, at the start),
        ``omega_bound`` (rad/s, used for dt), ``beta`` (s), ``steps``
    figures : dict, exact over every row: ``max_error`` (m) and
        ``max_error_time`` (s), ``mean_error``, ``max_tilt``, ``start_tilt``,
        ``max_rotation`` (rad), ``max_abs_rpy`` (3, rad), ``min_tension``
        (N, the smallest at a row), ``min_tension_time``,
        ``min_tension_cable`` (1..6), ``max_tension``,
        ``max_tension_deviation`` (N, from the planned tensions)
    bin_rows : int, rows per point of the series (1: every row)
    """

    t: np.ndarray
    p: np.ndarray
    p_plan: np.ndarray
    error: np.ndarray
    quaternion: np.ndarray
    rpy: np.ndarray
    tilt: np.ndarray
    angular_velocity: np.ndarray
    tensions: np.ndarray
    tensions_plan: np.ndarray
    min_tension: np.ndarray
    energy: np.ndarray
    slack: list
    tolerance: float
    ok: bool
    message: str
    case: Case
    settings: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)
    bin_rows: int = 1

    @property
    def max_error(self) -> float:
        """Largest |p - p_plan|, m."""
        return self.figures["max_error"]

    @property
    def max_tilt(self) -> float:
        """Largest tilt from the vertical, rad."""
        return self.figures["max_tilt"]

    @property
    def max_rotation(self) -> float:
        """Largest rotation angle from the planned orientation, rad."""
        return self.figures["max_rotation"]

    def summary(self) -> dict:
        """The headline figures, JSON-ready (SI units, rad): ``figures``
        less ``min_tension_cable``, with ``ok``, ``message``, the first
        :data:`SUMMARY_SLACK_EVENTS` slack events and ``slack_event_count``
        (all of them), the case, the settings and ``bin_rows``."""
        figures = {k: v for k, v in self.figures.items() if k != "min_tension_cable"}
        return {"ok": self.ok, "message": self.message, **figures,
                "slack_events": [{"cable": e.cable, "start": e.start, "end": e.end}
                                 for e in self.slack[:SUMMARY_SLACK_EVENTS]],
                "slack_event_count": len(self.slack),
                "case": self.case.describe(), "settings": dict(self.settings),
                "bin_rows": self.bin_rows}


def verdict(figures: Figures, slack, tension_limit: float = np.inf) -> tuple:
    """(ok, message) of one case from its :class:`~planner.simulate.simrecord.Figures`
    and slack events; a peak tension above the robot's limit is reported in
    the message (it does not change ``ok``)."""
    parts = []
    v, tolerance = figures.values, figures.tolerance
    high, low = figures.step_high, figures.step_low
    peak = (f"; peak tension {high[0]:.4g} N on cable {high[1]} at t = {high[2]:.4f} s "
            f"exceeds the limit {tension_limit:g} N" if high[0] > tension_limit else "")
    if slack:
        first = slack[0]
        cables = sorted({e.cable for e in slack})
        total = sum(e.duration for e in slack)
        parts.append(f"{first.describe()} ({len(slack)} slack event(s) on cable(s) "
                     f"{', '.join(map(str, cables))}, {_duration(total)} in all)")
    if figures.first_out is not None:
        t_out, e_out = figures.first_out
        parts.append(f"the platform left the plan at t = {t_out:.4f} s: |p_sim - p_plan| "
                     f"= {1e3 * e_out:.4g} mm > {1e3 * tolerance:g} mm "
                     f"(largest {1e3 * v['max_error']:.3g} mm at t = "
                     f"{v['max_error_time']:.4f} s)")
    if parts:
        return False, "; ".join(parts) + peak
    return True, (f"tracked the plan: largest |p_sim - p_plan| {1e3 * v['max_error']:.3g} mm "
                  f"at t = {v['max_error_time']:.4f} s (tolerance {1e3 * tolerance:g} mm); "
                  f"every cable taut, smallest tension {low[0]:.3g} N on cable {low[1]} at "
                  f"t = {low[2]:.4f} s" + peak)
