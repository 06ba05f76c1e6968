"""Time-optimal timing along a given path (TOPP-RA), smoothed to C2.

The motion ``type: path`` is a geometric path through the waypoints, timed
as fast as the cable and winch limits allow.

Geometry
--------
The stops (first and last waypoint always) split the waypoints into
*segments*.  Each segment is one quintic interpolating spline p(s) through
its waypoints, in the chord-length parameter s (metres, close to arc
length), with p'' = p''' = 0 at its ends: p is C4 in s between consecutive
stops.  (A cubic spline would do for C2, but its p''' jumps at the
waypoints; the tensions then have kinks in s that the smoothing below turns
into narrow dips.  With a quintic the jerk is continuous too.)  What happens
at an intermediate stop depends on where it is:

- inside the static workspace (every tension >= the minimum at rest): the
  platform **rests** there (v = a = 0) and the path may turn any corner;
- outside it, the platform cannot rest, the acceleration at the stop is not
  zero and must stay continuous: the stop is a **turning point** (the
  pendulum's turn).  The next segment leaves along minus the arrival tangent,
  p'_next(0) = -p'_prev(S) (and p'' = 0 there), so p'(s) s-ddot is the same
  vector on both sides and the motion is C2 (even C3) through the turn.

Timing
------
Along p(s), with u = s-ddot and x = s-dot^2, pdd = p' u + p'' x, so each cable
tension tau_i = L_i(p) (pdd - g) (L the 6x3 map of
:mod:`planner.robot.kinetostatics`, linear in pdd - g) and each winch acceleration
rho'' = (|p'_perp|^2 / rho - e.p'') x - (e.p') u are linear in (u, x); the
winch speed |rho'| = |e.p'| sqrt(x) bounds x.  TOPP-RA (:mod:`toppra`, the
seidel solver, interpolation discretisation) times each segment from zero to
zero path speed, so toppra's known problems with a non-zero start speed never
arise.  A segment that cannot be timed is diagnosed from toppra's reachable
and controllable sets: the message names the segment, the place, the speed
the swing can reach against the speed the stop needs, and the constraints
(cable, winch) that bind on either side.

Smoothing
---------
TOPP-RA's s-ddot is piecewise constant: the tensions jump.  Segments joined by
turning points form a *run* between two rests; along a run the signed
coordinate sigma (it changes direction at every turn) is convolved in time
with a triangle kernel of half-width h.  That gives a profile with continuous
jerk that starts and ends at rest exactly (the convolution of a constant is
the constant), lasting 2h longer.  The kernel averages nearby feasible states
and the constraints are linear in (u, x) at fixed s, so the smoothed state is
feasible up to the change of position inside the window: TOPP-RA runs with
limits tightened by a small margin that covers it.  Averaging also lowers
each turning point a little; a C3 correction (smoothstep hats between the
turns, zero at the run's ends) puts every turn back exactly on its waypoint
with zero speed.  The result is checked with :func:`planner.solve.check` at
the output rate and at four times it (the controller interpolates between
samples).  While it fails, the margin grows through :data:`MARGINS` (or,
where TOPP-RA finds no timing with the larger margin, bisects back towards
the last one that worked), and a winch-jerk violation scales h by the
measured excess (the smoothing's jerk is about the jump of s-ddot over h).
The details report the slow-down, duration / TOPP-RA's duration with the
exact limits: typically 0.5-2% (2h per run, plus the margin), more for short
moves whose jerk the winch limit binds, which TOPP-RA does not model.

Modules
-------
:mod:`~planner.motions.path.geometry` (the segments and their splines),
:mod:`~planner.motions.path.rows` (the constraints, linear in (u, x)),
:mod:`~planner.motions.path.timing` (TOPP-RA on one segment),
:mod:`~planner.motions.path.diagnosis` (why a segment cannot be timed),
:mod:`~planner.motions.path.smooth` (the smoothing of a run) and
:mod:`~planner.motions.path.plan` (:func:`plan_path`: the tries).
"""

from .diagnosis import POSITION_SAMPLES_PER_M, diagnose, position_violation
from .geometry import Segment, build_segments, point_text
from .plan import FINE_FACTOR, MARGINS, MAX_TRIES, SMOOTH_H, SMOOTH_H_MAX, plan_path
from .rows import Rows, path_rows, tension_matrix, tension_sets
from .smooth import SmoothRun, jerk_bound_h, runs
from .timing import (GRID_MAX, GRID_MIN, GRID_STEP, SegmentTiming, ToppraTrajectory, quiet_toppra,
                     time_segment)

__all__ = ["FINE_FACTOR", "GRID_MAX", "GRID_MIN", "GRID_STEP", "MARGINS", "MAX_TRIES",
           "POSITION_SAMPLES_PER_M", "Rows", "SMOOTH_H", "SMOOTH_H_MAX", "Segment",
           "SegmentTiming", "SmoothRun", "ToppraTrajectory", "build_segments", "diagnose",
           "jerk_bound_h", "path_rows", "plan_path", "point_text", "position_violation",
           "quiet_toppra", "runs", "tension_matrix", "tension_sets", "time_segment"]
