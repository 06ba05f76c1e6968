"""The verifier: the gate before any export.

:func:`verify` checks sampled positions and accelerations against every
constraint of the robot, whatever made the trajectory.  Each constraint is
a margin that is >= 0 when satisfied, in the constraint's own unit, whose
formula, bounds and limit are the constraint's record in the catalogue
(:mod:`planner.feasibility.constraints`, :meth:`Constraint.margin`): e.g.
``tension`` min(tau_i - tau_min, tau_max - tau_i) in N, ``winch_speed``
max_speed - |motor speed| in rad/s (winch rows when ``v`` is given, the jerk
row when the jerk is given too).

The winch rows check the command the winch plays: the pair's length less
its mean cable stretch (:mod:`planner.robot.elastic`), when the jerk is given
(the stretch's rate needs the tension's, hence the jerk); the geometric
rates otherwise.  With an uncertainty set on the robot the tension margin
takes the least and greatest tension over its mass and centre-of-mass
errors (:func:`planner.robot.kinetostatics.evaluate`, ``tension_low`` and
``tension_high``): exact bounds for rigid cables.  Names, units, limits
and ``where`` labels come from the catalogue,
:mod:`planner.feasibility.constraints`.

Samples are processed in chunks, so memory stays flat in N.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Optional, cast

import numpy as np
from numpy.typing import ArrayLike

from .constraints import CABLE_PAIRS, CONSTRAINTS, PAIR_COMBOS, checked
from ..robot.elastic import command
from ..errors import REAL_KINDS, InputError
from ..robot.kinetostatics import evaluate_rows
from ..robot.robot import Robot
from ..robot.winch import cable_rates, motor_scale

#: Samples per chunk: small enough for the temporaries to stay in cache.
CHUNK = 16384
#: Samples a chunk borrows from each neighbour: the command's stretch part
#: takes three centred differences (:func:`planner.robot.elastic.command`).
_OVERLAP = 4
#: Threads that check chunks in parallel.
WORKERS = min(4, os.cpu_count() or 1)

# The 12 pairs of cables from different parallelograms (0-based cable indices),
# grouped by the two parallelograms: (12, 34), (12, 56), (34, 56).
_COMBOS = np.array(PAIR_COMBOS)
_CROSS = list(CABLE_PAIRS)
_CI = np.array([c[0] for c in _CROSS])
_CK = np.array([c[1] for c in _CROSS])


@dataclass(frozen=True)
class ConstraintResult:
    """The worst case of one constraint over all samples.

    Attributes
    ----------
    name : str
        Constraint name (see the module docstring).
    margin : float
        Worst margin; >= 0 means satisfied everywhere.
    unit : str
    where : str
        The cable(s) or pair where it binds, e.g. ``"cable 3"``.
    time : float
        Time of the worst sample, s.
    index : int
        Index of the worst sample.
    first_violation : float or None
        Earliest time at which the margin is negative, s.
    """

    name: str
    margin: float
    unit: str
    where: str
    time: float
    index: int
    first_violation: Optional[float] = None

    @property
    def satisfied(self) -> bool:
        return bool(self.margin >= 0)

    def describe(self) -> str:
        """One line: the constraint, its worst margin, where and when."""
        state = "ok" if self.satisfied else "VIOLATED"
        text = (f"{self.name}: {state}, worst margin {self.margin:.6g} {self.unit} "
                f"at {self.where}, t = {self.time:.4f} s")
        if self.first_violation is not None:
            text += f" (first violated at t = {self.first_violation:.4f} s)"
        return text


@dataclass
class Report:
    """What :func:`verify` found.

    Attributes
    ----------
    constraints : dict of str -> ConstraintResult
    samples : int
    simulation : dict or None
        Set by :func:`planner.export_csv`: the elastic gate's summary
        (:class:`planner.simulate.gate.GateResult`), None when not simulated.
    """

    constraints: dict = field(default_factory=dict)
    samples: int = 0
    simulation: Optional[dict] = None

    @property
    def feasible(self) -> bool:
        """True when every constraint holds at every sample."""
        return all(c.satisfied for c in self.constraints.values())

    @property
    def violations(self) -> list:
        """The violated constraints, earliest first."""
        bad = [c for c in self.constraints.values() if not c.satisfied]
        return sorted(bad, key=lambda c: c.first_violation)

    def __getitem__(self, name) -> ConstraintResult:
        return self.constraints[name]

    def summary(self) -> str:
        """A multi-line text, one line per constraint."""
        head = "feasible" if self.feasible else "INFEASIBLE"
        lines = [f"{head}: {self.samples} samples checked"]
        lines += ["  " + c.describe() for c in self.constraints.values()]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """Plain data for JSON (the export sidecar, ``--json``)."""
        return {"feasible": self.feasible, "samples": self.samples,
                "constraints": {k: {**asdict(c), "satisfied": c.satisfied}
                                for k, c in self.constraints.items()}}


def _reduce(margins, offset):
    """Worst entry of a (columns, n) margin array: (margin, sample, column, first bad sample).

    NaN counts as violated (-inf).  Samples are offset to global indices.
    """
    per_sample = margins.min(axis=0)                # NaN propagates into its sample
    per_sample = np.where(np.isnan(per_sample), -np.inf, per_sample)
    k = int(np.argmin(per_sample))
    column = np.where(np.isnan(margins[:, k]), -np.inf, margins[:, k])
    col = int(np.argmin(column))
    bad = np.flatnonzero(per_sample < 0)
    return (float(per_sample[k]), offset + k, col, offset + int(bad[0]) if bad.size else None)


def _merge(parts):
    """Combine timed chunk reductions in sample order (earliest worst sample wins ties)."""
    worst = min(parts, key=lambda r: r[0])            # min() keeps the first of equals
    first = next((r for r in parts if r[3] is not None), None)
    return (*worst[:3], None if first is None else first[3], worst[4],
            None if first is None else first[5])


def _segment_distances(robot, p, rho_pairs):
    """Shortest distances between the 12 cable pairs of different parallelograms.

    Cable i of pair k runs from a_i to p + b_i, direction d1 = p - a*_k.
    Closest points of two segments by Ericson's clamped method ("Real-Time
    Collision Detection", 5.1.9), vectorised over (3 pair combinations, 4
    cable pairs each, n).  Every dot product it needs is affine or quadratic
    in p: |d1|^2 = rho_k^2, d1.d2 depend only on the two parallelograms, and
    d1.r, d2.r (r = a_i - a_k) from one product p.r per cable pair.

    Returns
    -------
    ndarray, shape (12, n), m, rows in the order of ``_CROSS``
    """
    astar, frame = robot.astar, robot.frame
    r = frame[_CI] - frame[_CK]                                   # (12, 3)
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    # Products with K = 3 written out: no BLAS call (its threads would fight
    # the verifier's own) and faster than one for this shape.
    pr = (r[:, 0, None] * px + r[:, 1, None] * py + r[:, 2, None] * pz).reshape(3, 4, -1)
    c = pr - np.einsum("pc,pc->p", astar[_CI // 2], r).reshape(3, 4, 1)   # d1 . r
    f = pr - np.einsum("pc,pc->p", astar[_CK // 2], r).reshape(3, 4, 1)   # d2 . r
    k1, k2 = _COMBOS[:, 0], _COMBOS[:, 1]
    # d1 . d2 = |p|^2 - p.(a*_k + a*_m) + a*_k.a*_m, per combination (3, 1, n)
    pp = px * px + py * py + pz * pz
    q = astar[k1] + astar[k2]
    b = (pp - (q[:, 0, None] * px + q[:, 1, None] * py + q[:, 2, None] * pz)
         + np.einsum("pc,pc->p", astar[k1], astar[k2])[:, None])[:, None, :]
    rho2 = rho_pairs ** 2
    a, e = rho2[k1][:, None, :], rho2[k2][:, None, :]
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip((b * f - c * e) / denom, 0, 1)
        s = np.where(denom > 1e-12 * a * e, s, 0.0)
        t = (b * s + f) / e
        s = np.where(t < 0, np.clip(-c / a, 0, 1), np.where(t > 1, np.clip((b - c) / a, 0, 1), s))
    np.clip(t, 0, 1, out=t)
    # |r + s d1 - t d2|^2 expanded
    rr = np.einsum("pc,pc->p", r, r).reshape(3, 4, 1)
    dist2 = rr + s * (s * a + 2 * (c - t * b)) + t * (t * e - 2 * f)
    np.maximum(dist2, 0.0, out=dist2)
    return np.sqrt(dist2).reshape(12, -1)


def verify(robot: Robot, t: ArrayLike, p: ArrayLike, pdd: ArrayLike,
           v: Optional[ArrayLike] = None, jerk: Optional[ArrayLike] = None,
           commanded: bool = True) -> Report:
    """Check a sampled trajectory against every constraint.

    Parameters
    ----------
    robot : Robot
    t : array_like, shape (N,)
        Sample times, s.
    p : array_like, shape (N, 3)
        Positions of P, m.
    pdd : array_like, shape (N, 3)
        Accelerations, m/s^2.
    v : array_like, shape (N, 3), optional
        Velocities, m/s; with a winch that has speed or acceleration limits,
        enables the winch checks.
    jerk : array_like, shape (N, 3), optional
        Jerks, m/s^3; enables the winch jerk check (needs ``v``).
    commanded : bool
        Check the winch rows on the stretch-compensated command (with
        ``jerk``), as the winch plays it; False checks the geometric rates
        of a rigid-cable plan (what the planners optimise before smoothing).

    Returns
    -------
    Report

    Raises
    ------
    TypeError
        When ``robot`` is not a Robot, or ``t``, ``p`` or ``pdd`` is None.
    InputError
        (a ValueError) for arrays of the wrong shape (``t`` not (N,), the
        others not (N, 3) with the N of ``t``, e.g. (3, N)), no sample, values
        that are not numbers or not finite, times that do not increase
        strictly; the message names the argument and the shapes
        (:func:`samples_of`).
    """
    t, p, pdd, v, jerk = samples_of(robot, t, p, pdd, v, jerk)
    stream = VerifyStream(robot, v is not None, jerk is not None, commanded)
    with np.errstate(over="ignore", invalid="ignore"):   # huge values: margins of -inf
        stream.add(t, p, pdd, v, jerk)
        return stream.report()


class VerifyStream:
    """:func:`verify` over a trajectory given piece by piece, in flat memory.

    Feed consecutive pieces with :meth:`add` (each with the samples around
    it that the command's centred differences need, :data:`_OVERLAP` on
    each side), then :meth:`report` gives the report :func:`verify` gives
    on the whole.

    Parameters
    ----------
    robot : Robot
    velocities, jerks : bool
        Whether the pieces come with velocities and jerks (see :func:`verify`).
    commanded : bool
        As in :func:`verify`.
    """

    #: Samples of context a piece needs on each side (fewer at the ends).
    CONTEXT = _OVERLAP

    def __init__(self, robot: Robot, velocities: bool, jerks: bool, commanded: bool = True):
        self.robot = robot
        self.specs = checked(robot, velocities, jerks)
        self.rates = _winch_checks(robot, self.specs)
        self.commanded = commanded
        self.samples = 0
        self.parts: list[dict] = []

    def add(self, t: np.ndarray, p: ArrayLike, pdd: ArrayLike, v: Optional[ArrayLike] = None,
            jerk: Optional[ArrayLike] = None, keep: slice = slice(None)) -> None:
        """Check the samples ``keep`` of a piece, the next after those added.

        Parameters
        ----------
        t : ndarray, shape (n,); p, pdd, v, jerk : ndarray, shape (n, 3)
            As in :func:`verify`, for the piece and its context.
        keep : slice
            The piece's own samples (contiguous); the others are context.
        """
        n = len(t)
        for name, x in (("t", t), ("p", p), ("pdd", pdd), ("v", v), ("jerk", jerk)):
            if x is not None and not np.all(np.isfinite(x)):
                raise ValueError(f"{name} holds non-finite values")
        start, stop, _ = keep.indices(n)
        offset = self.samples - start          # piece index + offset = global index

        def check(lo_keep):
            hi_keep = min(lo_keep + CHUNK, stop)
            # Samples more on each side for the command's centred differences.
            lo, hi = max(0, lo_keep - _OVERLAP), min(n, hi_keep + _OVERLAP)
            chunk = _chunk_margins(self.robot, p[lo:hi], pdd[lo:hi],
                                   None if v is None else v[lo:hi],
                                   None if jerk is None else jerk[lo:hi], self.rates,
                                   t[lo:hi] if self.commanded else None)
            part = slice(lo_keep - lo, hi_keep - lo)
            return {k: _timed(_reduce(m[:, part], lo_keep), t, offset)
                    for k, m in chunk.items()}

        starts = range(start, stop, CHUNK)
        if len(starts) > 1 and WORKERS > 1:
            # numpy releases the GIL inside its loops: chunks run in parallel.
            with ThreadPoolExecutor(WORKERS) as pool:
                parts = list(pool.map(check, starts))
        else:
            parts = [check(s) for s in starts]
        self.parts.extend(_merge_all(parts, self.specs) if parts else [])   # one per piece
        self.samples += max(0, stop - start)

    def report(self) -> Report:
        """The report on every sample added."""
        if not self.parts:
            raise ValueError("verify needs at least one sample")
        results = {}
        merged = _merge_all(self.parts, self.specs)[0]
        for spec in self.specs:
            margin, index, col, first, time, first_time = merged[spec.name]
            results[spec.name] = ConstraintResult(spec.name, margin, spec.unit, spec.labels[col],
                                                  time, index, first_time)
        return Report(results, self.samples)


def _timed(reduction, t, offset):
    """A chunk reduction with global indices and the times they point at."""
    margin, k, col, first = reduction
    return (margin, k + offset, col, None if first is None else first + offset,
            float(t[k]), None if first is None else float(t[first]))


def _merge_all(parts, specs) -> list:
    """One part that is the merge of ``parts`` (dicts of reductions by name)."""
    return [{spec.name: _merge([part[spec.name] for part in parts]) for spec in specs}]


#: (t, p, pdd, v, jerk) of :func:`samples_of`.
_Samples = tuple[np.ndarray, np.ndarray, np.ndarray, Optional[np.ndarray], Optional[np.ndarray]]


def samples_of(robot: Robot, t: ArrayLike, p: ArrayLike, pdd: ArrayLike,
               v: Optional[ArrayLike] = None, jerk: Optional[ArrayLike] = None) -> _Samples:
    """The arguments of :func:`verify` as float arrays, checked.

    Returns
    -------
    t : ndarray, shape (N,)
    p, pdd : ndarray, shape (N, 3)
    v, jerk : ndarray, shape (N, 3), or None

    Raises
    ------
    TypeError
        When ``robot`` is not a :class:`planner.Robot` or a required array is None.
    InputError
        (a ValueError) naming the argument: not numbers, ``t`` not 1-D or not
        strictly increasing, an array not (N, 3), lengths that disagree, no
        sample, a non-finite value.
    """
    if not isinstance(robot, Robot):
        raise TypeError(f"robot must be a planner.Robot, got {type(robot).__name__}")
    t = _array("t", t)
    if t.ndim != 1:
        raise InputError(("t",), f"must be 1-D, shape (N,), got shape {t.shape}")
    n = len(t)
    if n == 0:
        raise InputError(("t",), "holds no sample: verify needs at least one")
    out: list[Optional[np.ndarray]] = [t]
    for name, x in (("p", p), ("pdd", pdd), ("v", v), ("jerk", jerk)):
        if x is None and name in ("v", "jerk"):
            out.append(None)
            continue
        x = _array(name, x)
        if x.shape != (n, 3):
            raise InputError((name,), f"must have shape (N, 3) = ({n}, 3), one row per "
                             f"sample of t (shape {t.shape}), got shape {x.shape}")
        out.append(x)
    for name, x in zip(("t", "p", "pdd", "v", "jerk"), out):
        if x is not None and not np.all(np.isfinite(x)):
            k = int(np.flatnonzero(~np.isfinite(x).reshape(n, -1).all(axis=1))[0])
            raise InputError((name,), f"holds a non-finite value at sample {k}",
                             x[k].tolist())
    back = np.flatnonzero(~(np.diff(t) > 0))
    if len(back):
        k = int(back[0])
        raise InputError(("t",), f"must increase strictly: t[{k + 1}] = {t[k + 1]!r} after "
                         f"t[{k}] = {t[k]!r}")
    return cast(_Samples, tuple(out))          # only v and jerk may be None


def _array(name, x) -> np.ndarray:
    """``x`` as a float array; InputError (or TypeError for None) naming ``name``.

    The kinds of :data:`planner.errors.REAL_KINDS`, and unlike the other
    entry points an object array, converted if its elements are numbers
    (a complex or a mapping among them fails the conversion)."""
    if x is None:
        raise TypeError(f"{name} is required: an array of numbers, got None")
    try:
        raw = np.asarray(x)
        if raw.dtype.kind not in REAL_KINDS + "O":      # text, complex, dates...
            raise TypeError(f"not {raw.dtype}")
        return raw.astype(float)
    except (TypeError, ValueError) as exc:
        why = str(exc).split(". ")[0]
        raise InputError((name,), f"must be an array of real numbers, got a "
                         f"{type(x).__name__} ({why})") from None


def margins(robot: Robot, t: ArrayLike, p: ArrayLike, pdd: ArrayLike,
            v: Optional[ArrayLike] = None, jerk: Optional[ArrayLike] = None,
            commanded: bool = True) -> dict:
    """Every constraint's margin at every sample (for plots), unreduced.

    Parameters are those of :func:`verify`.

    Returns
    -------
    dict of str -> ndarray, shape (N, columns)
        Keyed like :attr:`Report.constraints`; columns as in its ``where``
        labels (six cables, three pairs, one, or twelve cable pairs).
    """
    t, p, pdd, v, jerk = samples_of(robot, t, p, pdd, v, jerk)
    rates = _winch_checks(robot, checked(robot, v is not None, jerk is not None))
    rows = _chunk_margins(robot, p, pdd, v, jerk, rates, t if commanded else None)
    return {name: m.T for name, m in rows.items()}


def _winch_checks(robot, specs) -> list:
    """The winch checks among ``specs``: (name, derivative order)."""
    return [(c.name, c.order) for c in specs if c.order is not None]


def _chunk_margins(robot, p, pdd, v, jerk, rates, t=None) -> dict:
    """Margin arrays (columns, n) of every constraint for one chunk of samples.

    The winch rows check what the winch is commanded: with the jerk given,
    the geometric rates less those of the pair's mean stretch
    (:func:`planner.robot.elastic.command`; its second and third derivatives need
    the times ``t`` of at least two samples)."""
    st = evaluate_rows(robot, p, pdd)
    spec = CONSTRAINTS
    out = {"tension": spec["tension"].margin(robot, st.tension_low, st.tension_high),
           "tension_ratio": spec["tension_ratio"].margin(robot, st.sigma)}
    if spec["cable_length"].applies(robot):
        out["cable_length"] = spec["cable_length"].margin(robot, st.rho)
    out["singularity_plane"] = spec["singularity_plane"].margin(robot, st.h)[None, :]
    out["constraint_singularity"] = spec["constraint_singularity"].margin(robot,
                                                                         st.kappa)[None, :]
    out["interference"] = spec["interference"].margin(robot,
                                                      _segment_distances(robot, p, st.rho))
    if rates:
        scale = motor_scale(robot.winch)
        derivs: tuple
        if jerk is not None and t is not None and len(t) >= 2:
            cmd = command(robot, p, v, pdd, jerk, t, tau=st.tensions.T)
            derivs = (None, cmd["rate"], cmd["acceleration"], cmd["jerk"])
        else:
            derivs = cable_rates(robot, p, v, pdd, jerk)
        for key, order in rates:
            out[key] = spec[key].margin(robot, scale * derivs[order].T)
    return out
