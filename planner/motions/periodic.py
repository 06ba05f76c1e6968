"""Periodic ellipses and their closed-form feasibility (paper Sec. 3-4, after [9]).

On p(t) = c + u cos(wt) + v sin(wt) the acceleration is pdd = -w^2 (p - c),
so pdd - g = W (c - p) + g z with W = w^2.  The kinetostatic system (Eq. 4)
is linear in pdd - g, hence every cable tension at phase theta is affine in W:

    tau_i(theta, W) = W alpha_i(theta) + beta_i(theta),

with beta_i the static tension at p(theta) and alpha_i the tension for
pdd - g = c - p.  Each phase and cable turns tau_min <= tau_i <= tau_max into an
interval of W, and the feasible W are their intersection over theta: one
interval [W_lo, W_hi], found on a dense phase grid refined around its
binding phases.  The winch limits bound w; the position constraints do not.

The special frequency w* = sqrt(g / h*) (h* the height of Pi above c) puts
P* = c + (g / W) z on Pi: the tensions stay positive for any amplitude keeping
P below Pi, when c lies under the A* triangle.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..feasibility.constraints import POSITION_ONLY, WINCH_ROWS, limit
from ..robot.kinetostatics import evaluate
from ..feasibility.result import Result, check
from ..feasibility.stats import PeriodicStats, PlanDetails, SolveStats
from ..feasibility.trajectory import Piecewise, Trajectory
from ..feasibility.verify import verify
from ..robot.winch import cable_rates, motor_scale
from ..robot.workspace import in_static_workspace
from . import curves
from .periodic_opt import Window, optimise_periodic, optimise_transition
from .transitions import Swing, verified_rest_move

#: Phase samples of the dense grid (then refined near the binding phases).
PHASES = 3600
_POSITION_CONSTRAINTS = POSITION_ONLY


@dataclass(frozen=True)
class Ellipse:
    """p(theta) = center + u cos(theta) + v sin(theta); lines and circles included.

    Attributes
    ----------
    center, u, v : ndarray, shape (3,)
        m.
    """

    center: np.ndarray
    u: np.ndarray
    v: np.ndarray

    @classmethod
    def of(cls, center, u, v) -> "Ellipse":
        return cls(*(np.asarray(x, dtype=float).reshape(3) for x in (center, u, v)))

    def scaled(self, factor: float) -> "Ellipse":
        """The same ellipse with both semi-axes times ``factor``."""
        return Ellipse(self.center, factor * self.u, factor * self.v)

    def orbit(self, w: float):
        """The motion at frequency w, rad/s: ``orbit(t) -> (p, v, a, j)``, each (N, 3)."""
        def at(t):
            p, d1, d2, d3 = self.derivatives(w * np.asarray(t, dtype=float))
            return p, w * d1, w ** 2 * d2, w ** 3 * d3
        return at

    def derivatives(self, theta):
        """p and its first three theta-derivatives, each (N, 3)."""
        th = np.atleast_1d(np.asarray(theta, dtype=float))[:, None]
        cos, sin = np.cos(th), np.sin(th)
        rel = self.u * cos + self.v * sin
        d1 = -self.u * sin + self.v * cos
        return self.center + rel, d1, -rel, -d1


@dataclass
class Band:
    """The feasible frequencies of an ellipse.

    Attributes
    ----------
    low, high : float
        The band [low, high] in rad/s; ``low > high`` when it is empty.
    binds_low, binds_high : str
        What sets each end, e.g. ``"tension >= 1 N, cable 3, phase 2.094 rad"``.
    natural : float
        The special frequency w*, rad/s (nan when c is not below Pi).
    blocked_by : list of str
        w-independent constraints the ellipse violates (then the band is empty).
    """

    low: float
    high: float
    binds_low: str
    binds_high: str
    natural: float
    blocked_by: list = field(default_factory=list)

    @property
    def empty(self) -> bool:
        return bool(self.blocked_by) or not self.low <= self.high

    def contains(self, w: float) -> bool:
        return not self.empty and self.low <= w <= self.high

    def describe(self) -> str:
        if self.blocked_by:
            return "no frequency is feasible: " + "; ".join(self.blocked_by)
        if not self.low <= self.high:
            return (f"no frequency is feasible: the tension limits need w >= {self.low:.6g} "
                    f"({self.binds_low}) and w <= {self.high:.6g} ({self.binds_high})")
        return (f"feasible band {self.low:.6g} <= w <= {self.high:.6g} rad/s "
                f"(low end: {self.binds_low}; high end: {self.binds_high}); "
                f"w* = {self.natural:.6g} rad/s")


def special_frequency(robot, center) -> float:
    """w* = sqrt(g / h*), h* the vertical distance from ``center`` up to Pi, rad/s.

    Pi may be tilted, so h* is measured along z, not along Pi's normal.
    Returns nan when the centre is not below Pi.
    """
    depth = float(robot.height_below_plane(np.asarray(center, dtype=float))[0])
    h_vertical = depth / robot.plane_normal[2]
    return float(np.sqrt(robot.gravity / h_vertical)) if h_vertical > 0 else float("nan")


def _tension_terms(robot, ellipse, theta):
    """alpha, beta of tau = W alpha + beta at the phases, each (N, 6)."""
    p = ellipse.derivatives(theta)[0]
    beta = evaluate(robot, p, np.zeros_like(p)).tensions
    alpha = evaluate(robot, p, ellipse.center - p).tensions - beta
    return alpha, beta


def _w2_bounds(robot, ellipse, theta):
    """Lower and upper bounds on W = w^2 from the tension limits, each (N, 6)."""
    alpha, beta = _tension_terms(robot, ellipse, theta)
    t_lo, t_hi = limit(robot, "tension")
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (t_lo - beta) / alpha          # W bound from tau >= t_lo
        b = (t_hi - beta) / alpha          # W bound from tau <= t_hi
    pos, neg = alpha > 0, alpha < 0
    # alpha = 0: the tension does not depend on W; any W or none.
    holds = (beta >= t_lo) & (beta <= t_hi)
    lower = np.where(pos, a, np.where(neg, b, np.where(holds, -np.inf, np.inf)))
    upper = np.where(pos, b, np.where(neg, a, np.where(holds, np.inf, -np.inf)))
    return np.nan_to_num(lower, nan=np.inf), np.nan_to_num(upper, nan=-np.inf)


def _which_tension(robot, ellipse, theta, w2, cable):
    """Name the tension limit that binds at (theta, W): the nearer of min and max."""
    alpha, beta = _tension_terms(robot, ellipse, np.array([theta]))
    tau = w2 * alpha[0, cable] + beta[0, cable]
    t_lo, t_hi = limit(robot, "tension")
    bound = f">= {t_lo:g} N" if abs(tau - t_lo) <= abs(tau - t_hi) else f"<= {t_hi:g} N"
    return f"tension {bound}, cable {cable + 1}, phase {theta % (2 * np.pi):.4f} rad"


def _refine(func, theta_best, step, maximise):
    """Zoom a phase grid around ``theta_best`` to sharpen an extremum of func.

    ``func(theta) -> (N,)``; returns (best value, best phase).
    """
    best_t = theta_best
    for _ in range(4):
        grid = best_t + np.linspace(-step, step, 41)
        vals = func(grid)
        k = int(np.argmax(vals) if maximise else np.argmin(vals))
        best_t, step = grid[k], step / 20
    return float(func(np.array([best_t]))[0]), float(best_t)


def _winch_w_limits(robot, ellipse, theta):
    """Upper bounds on w from the winch limits, as (value, description) pairs."""
    winch = robot.winch
    if winch is None:
        return []
    p, d1, d2, d3 = ellipse.derivatives(theta)
    rates = cable_rates(robot, p, d1, d2, d3)   # theta-derivatives = time ones at w = 1
    scale = motor_scale(winch)
    out = []
    for row in WINCH_ROWS:
        order, top, name = row.order, row.limit(robot), row.label
        if top is None:
            continue
        peak = scale * np.abs(rates[order])
        k = np.unravel_index(np.argmax(peak), peak.shape)
        if peak[k] > 0:
            out.append(((top / peak[k]) ** (1.0 / order),
                        f"{name} <= {top:g}, winch {('12', '34', '56')[k[1]]}, "
                        f"phase {theta[k[0]]:.4f} rad"))
    return out


def position_violations(robot, ellipse, phases: int = PHASES) -> list:
    """The w-independent constraints the ellipse violates, as descriptions."""
    theta = np.linspace(0, 2 * np.pi, phases, endpoint=False)
    p = ellipse.derivatives(theta)[0]
    report = verify(robot, theta, p, np.zeros_like(p))     # "times" are the phases
    return [f"{c.name}: worst margin {c.margin:.6g} {c.unit} at {c.where}, phase "
            f"{c.time:.4f} rad" for c in (report.constraints.get(n) for n in _POSITION_CONSTRAINTS)
            if c is not None and not c.satisfied]


def frequency_band(robot, ellipse: Ellipse, phases: int = PHASES) -> Band:
    """The exact band of feasible frequencies of an ellipse.

    Parameters
    ----------
    robot : Robot
    ellipse : Ellipse
    phases : int
        Phase samples of the dense grid; each binding phase is then refined.

    Returns
    -------
    Band
    """
    theta = np.linspace(0, 2 * np.pi, phases, endpoint=False)
    step = theta[1]
    natural = special_frequency(robot, ellipse.center)
    blocked = position_violations(robot, ellipse, phases)
    lower, upper = _w2_bounds(robot, ellipse, theta)
    t_lo, t_hi = limit(robot, "tension")

    k_lo = np.unravel_index(np.argmax(lower), lower.shape)
    k_hi = np.unravel_index(np.argmin(upper), upper.shape)
    w2_lo, th_lo = _refine(lambda th: _w2_bounds(robot, ellipse, th)[0][:, k_lo[1]],
                           theta[k_lo[0]], step, maximise=True)
    w2_hi, th_hi = _refine(lambda th: _w2_bounds(robot, ellipse, th)[1][:, k_hi[1]],
                           theta[k_hi[0]], step, maximise=False)
    w2_lo = max(w2_lo, float(lower.max()), 0.0)
    w2_hi = min(w2_hi, float(upper.min()))
    binds_lo = (_which_tension(robot, ellipse, th_lo, w2_lo, k_lo[1])
                if w2_lo > 0 else "none (any slow motion)")
    binds_hi = _which_tension(robot, ellipse, th_hi, w2_hi, k_hi[1])
    low = float(np.sqrt(w2_lo))
    high = float(np.sqrt(w2_hi)) if w2_hi >= 0 else -np.inf
    if not np.isfinite(w2_hi):
        high, binds_hi = np.inf, "none"
    for w_max, why in _winch_w_limits(robot, ellipse, theta):
        if w_max < high:
            high, binds_hi = float(w_max), why
    return Band(low, high, binds_lo, binds_hi, natural, blocked)


def max_amplitude(robot, ellipse: Ellipse, w: float, upper: float = 100.0,
                  tol: float = 1e-6) -> float:
    """Largest factor s such that the ellipse scaled by s is feasible at w.

    Scans s upward to the first infeasible scale, then bisects; the answer is
    the end of the feasible run that starts at s = 0 (at most ``upper``).

    Returns
    -------
    float
        The factor on u and v (0 when even the centre is infeasible at rest).
    """
    def ok(s):
        return frequency_band(robot, ellipse.scaled(s), phases=720).contains(w)

    if not ok(1e-9):
        return 0.0
    lo, hi = 1e-9, None
    s = 0.05
    while s <= upper:
        if not ok(s):
            hi = s
            break
        lo, s = s, s * 1.5
    if hi is None:
        return float(upper) if ok(upper) else lo
    while hi - lo > tol * max(hi, 1.0):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


#: Swing-up lengths tried, in cycles, shortest first.
SWING_CYCLES = (1, 2, 3, 4, 6, 8, 12, 16, 24)


def plan_periodic(robot, spec, rate: float = 1000.0, progress: bool = False):
    """Plan ``type: periodic``: rest -> swing-up -> cycles -> swing-down -> rest.

    An ellipse uses the closed form (its frequency band, checked before
    anything is built); any other shape is first optimised into the feasible
    periodic motion closest to it (:mod:`planner.motions.periodic_opt`).

    Parameters
    ----------
    robot : Robot
    spec : planner.files.schema.PeriodicSpec
    rate : float
        Verification rate, Hz (the export rate).
    progress : bool
        Show a progress bar over the swing-up search.

    Returns
    -------
    planner.solve.Result
        ``details.motion`` (:class:`~planner.feasibility.stats.PeriodicStats`): the band
        or the optimisation figures, the frequency or period, the swing-up;
        ``details.solve``: the plan's time (and IPOPT's, for an optimised curve).
    """
    clock = time.perf_counter()
    result = _plan(robot, spec, rate, progress)
    solve = replace(result.details.solve, plan_time_s=time.perf_counter() - clock)
    result.details = replace(result.details, solve=solve)
    return result


def _with(details: PlanDetails, **figures) -> PlanDetails:
    """``details`` with these fields of its :class:`PeriodicStats` replaced."""
    assert details.motion is not None                     # a periodic plan's figures
    return replace(details, motion=replace(details.motion, **figures))


def _plan(robot, spec, rate, progress):
    """:func:`plan_periodic` but for the plan's time in ``details.solve``."""
    center = np.asarray(spec.center, dtype=float)
    if not in_static_workspace(robot, center, limit(robot, "tension")[0])[0]:
        return Result(False, None, None,
                      "the swing-up starts at rest at the centre, which must lie in the "
                      "static workspace (every tension >= the minimum at rest)",
                      PlanDetails(SolveStats(), PeriodicStats(shape=spec.shape)))
    found = (_ellipse_orbit(robot, spec) if spec.shape == "ellipse"
             else _optimised_orbit(robot, spec, rate, progress))
    if isinstance(found, Result):
        return found
    orbit, period, what, summary, details = found
    return _swing_and_rest(robot, spec, orbit, period, rate, progress, what, summary, details,
                           optimise_moves=spec.shape != "ellipse")


def _ellipse_orbit(robot, spec):
    """The closed-form orbit of an ellipse spec, checked against its frequency
    band: (orbit, period s, what, summary, details), or the failed Result."""
    ellipse = Ellipse.of(spec.center, spec.u, spec.v)
    band = frequency_band(robot, ellipse)
    w = band.natural if spec.frequency == "natural" else float(spec.frequency)
    details = PlanDetails(SolveStats(), PeriodicStats(
        spec.shape, band_rad_s=(float(band.low), float(band.high)), binds_low=band.binds_low,
        natural_frequency_rad_s=float(band.natural), binds_high=band.binds_high))
    if not np.isfinite(w):
        return Result(False, None, None, "the centre must lie below plane Pi for the "
                      "special frequency to exist", details)
    details = _with(details, frequency_rad_s=float(w), period_s=float(2 * np.pi / w))
    if not band.contains(w):
        return Result(False, None, None, f"frequency {w:.6g} rad/s is infeasible for "
                      f"this ellipse: {band.describe()}", details)
    return (ellipse.orbit(w), 2 * np.pi / w, f"periodic ellipse at w = {w:.6g} rad/s",
            band.describe(), details)


def _optimised_orbit(robot, spec, rate, progress):
    """The feasible periodic motion closest to a non-ellipse spec's curve
    (:func:`optimise_periodic`): (orbit, period s, what, summary, details),
    or the failed Result."""
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=1, desc=f"optimising the {spec.shape}", leave=False)
    solution = optimise_periodic(robot, reference_curve(spec), spec.period,
                                 nodes=spec.nodes, rate=rate)
    if bar is not None:
        bar.update(1)
        bar.close()
    details = PlanDetails(
        SolveStats(solve_time_s=float(solution.solve_time),
                   ipopt_iterations=int(solution.iterations)),
        PeriodicStats(spec.shape, period_s=float(solution.period), binding=tuple(solution.binding),
                      deviation_max_m=float(solution.deviation_max),
                      deviation_rms_m=float(solution.deviation_rms)))
    if not solution.success:
        return Result(False, None, solution.report,
                      f"no feasible periodic {spec.shape} found: {solution.message}", details)
    period = solution.period
    return (solution.orbit, period, f"optimised periodic {spec.shape} of period {period:.4f} s",
            solution.message, details)


def reference_curve(spec):
    """The reference closed curve of a non-ellipse periodic spec, r(phi) -> (N, 3)."""
    if spec.shape == "figure-eight":
        return curves.figure_eight(spec.center, spec.u, spec.v)
    if spec.shape == "rounded-square":
        return curves.rounded_square(spec.center, spec.u, spec.v)
    if spec.shape == "points":
        return curves.through_points(spec.points, spec.phases)
    return curves.ellipse(spec.center, spec.u, spec.v)


def _swing_and_rest(robot, spec, orbit, period, rate, progress, what, summary, details,
                    optimise_moves=False):
    """Swing up into the orbit from rest at the centre, follow it, swing down,
    and join the transition rest poses with verified jerk-limited moves.

    When no amplitude-growth swing is feasible and ``optimise_moves`` is set,
    the growth and decay phases of a 4-cycle swing start optimised C2 moves
    between rest and the orbit (:func:`planner.motions.periodic_opt.optimise_transition`).
    """

    center = np.asarray(spec.center, dtype=float)
    found = _core(robot, spec, orbit, period, rate, progress, details, optimise_moves)
    if isinstance(found, Result):
        return found
    core, how, details = found
    pieces = _with_rest_moves(robot, spec, center, core, rate, details)
    if isinstance(pieces, Result):
        return pieces
    trajectory = Piecewise(pieces) if len(pieces) > 1 else core
    report = check(robot, trajectory, rate)
    moves = [f"a {p.duration:.3f} s jerk-limited move {'from' if k == 0 else 'back to'} "
             f"rest at {np.round(p.start if k == 0 else p.end, 4).tolist()}"
             for k, p in enumerate(pieces) if p is not core]
    message = (f"{what} ({spec.cycles} cycles, {how}" + "".join(f", {m}" for m in moves)
               + f"), duration {trajectory.duration:.3f} s; {summary}")
    return Result(report.feasible, trajectory, report, message, details)


def _core(robot, spec, orbit, period, rate, progress, details, optimise_moves):
    """The swing-up, the cycles and the swing-down: (the core trajectory, how
    it reaches the orbit, ``details`` with its figures), or the failed Result;
    the shortest feasible swing of :data:`SWING_CYCLES`, else
    (``optimise_moves``) optimised transitions."""
    center = np.asarray(spec.center, dtype=float)
    swing, report = None, None
    cycles = SWING_CYCLES
    if progress:
        from tqdm import tqdm
        cycles = tqdm(cycles, desc="swing-up", unit="try", leave=False)
    for n in cycles:
        swing = Swing(orbit, center, period, spec.cycles, n, n)
        report = check(robot, swing, rate)
        if report.feasible:
            break
    if report.feasible:
        return (swing, f"swing-up and swing-down of {swing.up_cycles} cycles each",
                _with(details, swing_cycles=int(swing.up_cycles)))
    failed = (f"no swing-up of up to {SWING_CYCLES[-1]} cycles keeps the cables feasible "
              f"(the {swing.up_cycles}-cycle swing, t from its start: {swing.t_up:.3f} s up, "
              f"{swing.t_steady:.3f} s on the orbit, {swing.t_down:.3f} s down): "
              f"{report.violations[0].describe()}")
    if optimise_moves:
        return _optimised_core(robot, spec, orbit, period, rate, details, report, failed)
    return Result(False, swing, report, failed, details)


def _optimised_core(robot, spec, orbit, period, rate, details, report, failed):
    """The core with optimised C2 moves between rest and the orbit, started
    from the growth and decay of a 4-cycle swing
    (:func:`planner.motions.periodic_opt.optimise_transition`): (core, how,
    details), or the failed Result (``report``, ``failed``: the last swing's)."""
    center = np.asarray(spec.center, dtype=float)
    swing = Swing(orbit, center, period, spec.cycles, 4, 4)
    start = tuple(x[0] for x in orbit(np.array([0.0])))
    nodes = spec.nodes
    up, why = optimise_transition(robot, Window(swing, 0.0, swing.t_up), center, start,
                                  True, nodes, rate)
    down, why_down = (None, "") if up is None else optimise_transition(
        robot, Window(swing, swing.t_up + swing.t_steady, swing.t_down), center, start,
        False, nodes, rate)
    if up is None or down is None:
        move = "from rest to the orbit" if up is None else "from the orbit to rest"
        return Result(False, None, report,
                      f"{failed}; and the optimised move {move} failed (t from its start): "
                      f"{why or why_down}", details)
    steady = Trajectory(spec.cycles * period, orbit)
    core = Piecewise([up, steady, down], tol=1e-6)
    return core, (f"optimised transitions of {up.duration:.3f} s from rest and "
                  f"{down.duration:.3f} s back"), _with(details, transition_s=(
                      float(up.duration), float(down.duration)))


def _with_rest_moves(robot, spec, center, core, rate, details):
    """``[core]`` with the verified jerk-limited moves from and to the spec's
    transition rest poses (:func:`verified_rest_move`), or the failed Result."""
    pieces = [core]
    transition = spec.transition
    for name, start, end in (("from_rest", getattr(transition, "from_rest", None), center),
                             ("to_rest", center, getattr(transition, "to_rest", None))):
        other = start if name == "from_rest" else end
        if other is None or np.allclose(other, center, atol=1e-9):
            continue
        move, move_report = verified_rest_move(robot, start, end, rate)
        if move is None:
            return Result(False, None, move_report,
                          f"the {name} move between {np.round(start, 4).tolist()} and "
                          f"{np.round(end, 4).tolist()} is infeasible even when slow: "
                          f"{move_report.violations[0].describe()}", details)
        pieces = [move] + pieces if name == "from_rest" else pieces + [move]
    return pieces
