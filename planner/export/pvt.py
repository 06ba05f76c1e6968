"""The PVT table: the drum angles of a CSV at adaptive segment times.

A drive in PVT (position-velocity-time) mode gets a list of points (t_k,
theta_k, omega_k) and plays each segment [t_k, t_k+1] as the cubic Hermite
through its two end points: the one cubic that takes the position and the
speed given at both ends,

    theta(t) = h00(s) theta_k + h10(s) T omega_k + h01(s) theta_k+1 + h11(s) T omega_k+1,

s = (t - t_k) / T, T = t_k+1 - t_k, h00 = 2s^3 - 3s^2 + 1, h10 = s^3 - 2s^2 + s,
h01 = -2s^3 + 3s^2, h11 = s^3 - s^2.  That is the playback this module
fits and evaluates, for three reasons: it is what a PVT drive does with
the table (each segment from its two ends alone, no spline solved over the
whole table); it is the ``cubic`` playback of the 1 kHz CSV
(:func:`planner.simulate.rows.hermite`), so the elastic simulation plays a
table exactly when it is sampled at the CSV's rows (the Hermite through a
cubic's own values and slopes at two rows is that cubic); and with the
plan's own theta and omega at the knots, the drum angle and speed are
continuous at every knot, the acceleration steps there (by less as the
tolerance tightens).

:func:`fit_pvt` chooses the knots among the CSV's rows, shared by the three
winches, greedily: from each knot the farthest row whose segment keeps the
playback within the tolerance of the CSV's drum angle at *every* row it
spans, all three winches (the error lies between the knots, where it is
checked, not at them).  :func:`pvt_playback` evaluates a table at any
times; :func:`pvt_rows` gives the CSV columns with the drum columns
replaced by the table's playback, the command the elastic gate plays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import real_array
from ..robot.robot import PAIR_NAMES

#: Default largest |playback - theta| at a row, rad of drum.
DEFAULT_TOLERANCE = 1e-5

#: The drum columns the table stands for.
THETA = tuple(f"theta_{k}" for k in PAIR_NAMES)
OMEGA = tuple(f"omega_{k}" for k in PAIR_NAMES)

#: Number format of the table's angles and speeds (the CSV's); its times are
#: the CSV's row times, written as the shortest text that reads back exactly.
NUMBER_FORMAT = "%.12g"


@dataclass(frozen=True, eq=False)
class PvtTable:
    """A PVT table fitted to a CSV's drum angles (:func:`fit_pvt`).

    Attributes
    ----------
    times : ndarray, shape (K,)
        The segment times, s: rows of the CSV, the first and the last among them.
    angles, speeds : ndarray, shape (K, 3)
        Angle (rad) and speed (rad/s) of winches 12, 34, 56 at the times, as
        written (:data:`NUMBER_FORMAT`): drum, or motor with ``scale`` the
        gear ratio.
    scale : float
        Written value per drum radian: 1 for the drum, the gear ratio for the motor.
    tolerance : float
        The largest drum-angle error asked for, rad.
    max_error : float
        The largest |playback - theta| over every row of the CSV and the
        three winches, rad of drum (<= ``tolerance``).
    max_speed_error : float
        The same for the speed against the CSV's omega, rad/s of drum (not
        bounded by the fit: reported).
    rows : int
        Rows of the CSV.
    """

    times: np.ndarray
    angles: np.ndarray
    speeds: np.ndarray
    scale: float
    tolerance: float
    max_error: float
    max_speed_error: float
    rows: int

    @property
    def points(self) -> int:
        """Points of the table (K)."""
        return len(self.times)

    def drum(self) -> tuple:
        """(angles, speeds) of the drums, rad and rad/s, (K, 3) each."""
        return self.angles / self.scale, self.speeds / self.scale

    def summary(self) -> dict:
        """The table's figures, with units: points, rows, the tolerance fitted, errors."""
        return {"points": self.points, "rows": self.rows,
                "fitted_tolerance_rad": self.tolerance, "max_error_rad": self.max_error,
                "max_speed_error_rad_s": self.max_speed_error,
                "row_fraction": self.points / self.rows}


def validate_tolerance(tolerance) -> float:
    """``tolerance`` as a float; ValueError unless positive and finite."""
    try:
        value = float(tolerance)
    except (TypeError, ValueError):
        raise ValueError(f"tolerance must be a number, got {tolerance!r:.40}") from None
    if not (value > 0 and math.isfinite(value)):
        raise ValueError(f"tolerance must be positive and finite, got {value!r}")
    return value


def _columns(columns: dict) -> tuple:
    """(t (N,), theta (N, 3), omega (N, 3)) of CSV columns; ValueError for
    fewer than two rows, times that do not increase or values not finite."""
    missing = [c for c in ("t", *THETA, *OMEGA) if c not in columns]
    if missing:
        raise ValueError(f"the columns lack {', '.join(missing)}")
    t = real_array(columns["t"], "t", "fit_pvt").reshape(-1)
    theta = np.column_stack([real_array(columns[c], c, "fit_pvt") for c in THETA])
    omega = np.column_stack([real_array(columns[c], c, "fit_pvt") for c in OMEGA])
    if len(t) < 2 or theta.shape[0] != len(t) or omega.shape[0] != len(t):
        raise ValueError(f"a PVT table needs at least two rows of equal length, got {len(t)}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(theta))
            and np.all(np.isfinite(omega))):
        raise ValueError("the columns t, theta_*, omega_* hold a value that is not finite")
    if not np.all(np.diff(t) > 0):
        raise ValueError("the column t must increase row by row")
    return t, theta, omega


def _written(x: np.ndarray) -> np.ndarray:
    """``x`` as it reads back from the table's text (:data:`NUMBER_FORMAT`)."""
    return np.char.mod(NUMBER_FORMAT, x + 0.0).astype(float)


def _hermite(t0, t1, y0, y1, m0, m1, t) -> tuple:
    """Value and slope of the cubic Hermite of a segment [t0, t1] through
    (y0, m0), (y1, m1) at the times t; t0, t1 (M,) or scalars, y and m
    (M, 3) or (3,), t (M,)."""
    span = np.asarray(t1 - t0, dtype=float)
    s = ((t - t0) / span)[:, None]
    span = span[:, None] if span.ndim else span
    s2, s3 = s * s, s * s * s
    val = ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * span * m0
           + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * span * m1)
    der = ((6 * s2 - 6 * s) / span * (y0 - y1) + (3 * s2 - 4 * s + 1) * m0
           + (3 * s2 - 2 * s) * m1)
    return val, der


def _segment_error(t, y, dy, target, i: int, j: int) -> float:
    """Largest |Hermite of rows i, j - target| over rows i..j, three winches."""
    val, _ = _hermite(t[i], t[j], y[i], y[j], dy[i], dy[j], t[i:j + 1])
    return float(np.max(np.abs(val - target[i:j + 1])))


def _knots(t, y, dy, target, tol: float) -> list:
    """The knot rows, greedy: from each knot the farthest row (doubling the
    segment, then bisecting) whose segment keeps every row within ``tol``.
    A segment of one row interval has no row inside: it always holds."""
    last = len(t) - 1
    knots, i, guess = [0], 0, 1
    while i < last:
        good, bad = i + 1, None
        step = max(1, guess)
        while bad is None and good < last:
            j = min(last, i + step)
            if _segment_error(t, y, dy, target, i, j) <= tol:
                good, step = j, 2 * step
            else:
                bad = j
        while bad is not None and bad - good > 1:
            mid = (good + bad) // 2
            if _segment_error(t, y, dy, target, i, mid) <= tol:
                good = mid
            else:
                bad = mid
        knots.append(good)
        guess, i = good - i, good
    return knots


def fit_pvt(columns: dict, tolerance: float = DEFAULT_TOLERANCE, scale: float = 1.0) -> PvtTable:
    """The PVT table of a CSV's drum columns within ``tolerance``.

    Parameters
    ----------
    columns : dict of str -> ndarray, shape (N,)
        The CSV's columns (:func:`planner.export.export.read_csv`): ``t``,
        ``theta_ij``, ``omega_ij``.
    tolerance : float
        Largest |playback - theta_ij| at any row, rad of drum (> 0, finite).
    scale : float
        Written value per drum radian: 1 for the drum columns, the gear
        ratio for the motor's (``--side motor``); the fit holds the drum
        tolerance on the values as written (rounded to :data:`NUMBER_FORMAT`).

    Returns
    -------
    PvtTable
        Knots at rows of the CSV, the first and last included, shared by the
        three winches, with the CSV's theta and omega (times ``scale``).

    Raises
    ------
    ValueError
        For a tolerance or scale not positive and finite, or columns that
        lack t, theta_*, omega_*, have fewer than two rows, a value not
        finite or times that do not increase.
    """
    tol = validate_tolerance(tolerance)
    scale = float(scale)
    if not (scale > 0 and math.isfinite(scale)):
        raise ValueError(f"scale must be positive and finite, got {scale!r}")
    t, theta, omega = _columns(columns)
    y, dy = _written(scale * theta), _written(scale * omega)
    knots = _knots(t, y, dy, scale * theta, scale * tol)
    table = PvtTable(times=t[knots].copy(), angles=y[knots], speeds=dy[knots], scale=scale,
                     tolerance=tol, max_error=0.0, max_speed_error=0.0, rows=len(t))
    val, der = pvt_playback(table.times, table.angles, table.speeds, t)
    return PvtTable(**{**table.__dict__,
                       "max_error": float(np.max(np.abs(val - scale * theta))) / scale,
                       "max_speed_error": float(np.max(np.abs(der - scale * omega))) / scale})


def pvt_playback(times, angles, speeds, t, accelerations: bool = False) -> tuple:
    """A PVT table played as the drive plays it: the cubic Hermite of each
    segment through its end points (module docstring).

    Parameters
    ----------
    times : array_like, shape (K,)
        Increasing segment times, s, K >= 2.
    angles, speeds : array_like, shape (K, W)
        Angle and speed at the times (W winches).
    t : array_like, shape (M,)
        Times to evaluate, s, within [times[0], times[-1]].
    accelerations : bool
        Also return the acceleration (the cubic's second derivative; at a
        knot, that of the segment that starts there, the last knot that of
        the last segment).

    Returns
    -------
    angle, speed[, acceleration] : ndarray, shape (M, W)

    Raises
    ------
    ValueError
        For shapes that do not fit, times that do not increase, or a ``t``
        outside the table.
    """
    tk = real_array(times, "times", "pvt_playback").reshape(-1)
    yk = real_array(angles, "angles", "pvt_playback")
    mk = real_array(speeds, "speeds", "pvt_playback")
    t = real_array(t, "t", "pvt_playback").reshape(-1)
    if yk.ndim != 2 or yk.shape != mk.shape or yk.shape[0] != len(tk) or len(tk) < 2:
        raise ValueError(f"times (K,) with K >= 2, angles and speeds (K, W) are needed, got "
                         f"{tk.shape}, {yk.shape}, {mk.shape}")
    if not np.all(np.diff(tk) > 0):
        raise ValueError("the table's times must increase")
    if len(t) and not (t.min() >= tk[0] and t.max() <= tk[-1]):
        raise ValueError(f"t must lie within the table's times [{tk[0]:g}, {tk[-1]:g}] s")
    seg = np.clip(np.searchsorted(tk, t, side="right") - 1, 0, len(tk) - 2)
    t0, t1 = tk[seg], tk[seg + 1]
    val, der = _hermite(t0, t1, yk[seg], yk[seg + 1], mk[seg], mk[seg + 1], t)
    if not accelerations:
        return val, der
    span = (t1 - t0)[:, None]
    s = ((t - t0) / (t1 - t0))[:, None]
    acc = ((12 * s - 6) / span ** 2 * (yk[seg] - yk[seg + 1])
           + (6 * s - 4) / span * mk[seg] + (6 * s - 2) / span * mk[seg + 1])
    return val, der, acc


def pvt_rows(columns: dict, table: PvtTable) -> dict:
    """The CSV's columns with the drum angles and speeds replaced by the
    table's playback at its rows: the command the elastic gate plays.

    Only the drum columns change (the command the simulation plays,
    :mod:`planner.simulate.stream`); the platform's planned pose, speeds and
    tensions stay the plan's, so the tracking error the gate judges is the
    playback's distance from the plan.  Sampled at the rows and played
    ``cubic``, the table plays exactly (module docstring).  The motor
    columns, which the simulation does not read, are left out.
    """
    t = np.asarray(columns["t"], dtype=float)
    drum_angles, drum_speeds = table.drum()
    angle, speed = pvt_playback(table.times, drum_angles, drum_speeds, t)
    out = {c: v for c, v in columns.items() if not c.startswith("motor_")}
    for k, (a, w) in enumerate(zip(THETA, OMEGA)):
        out[a], out[w] = angle[:, k], speed[:, k]
    return out
