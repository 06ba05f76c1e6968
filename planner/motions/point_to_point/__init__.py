"""Optimal point-to-point motions beyond the static workspace (paper Sec. 7, ref. [5]).

The platform starts at rest inside the static workspace (SEW), reaches each
target with zero velocity -- but not zero acceleration: outside the SEW it
cannot rest, so at a target it hangs like a pendulum whose cable forces
point into the A* triangle -- and ends at rest.  The motion is C2 and of
bounded, piecewise-constant jerk.

How it is planned
-----------------
:class:`PointToPointProblem` holds the robot and the stops (start, targets,
end).  It transcribes the motion with a :class:`~planner.optimize.transcription.JerkTranscription`
(one segment per leg; the boundary conditions p = stop, v = 0 at every
stop, a = 0 at the two rest ends are fixed here, apart from the
transcription, and at every target the jerks on its two sides are
opposite, so that the smoothing for elastic cables passes it at rest:
:func:`.program.balance_stop_jerks`) and solves, in this order:

1. **Min-time** (every objective starts here): minimise sum T_s plus a tiny
   jerk regularisation ``jerk_weight`` * integral |j|^2 (1e-8 s^6/m^2 by
   default: 0.1-1 % of the duration for the Sec. 7 robot; it picks one of the
   many bang-bang-like optima and keeps the jerk finite where no winch jerk
   limit does).  Initial guesses, tried until one converges to a verified
   motion:

   - pendulum swings: each leg a chain of ``k`` half-periods of the linear
     pendulum (omega^2 = g / depth) hinged half-way between its turning
     points, which alternate sides with growing amplitude:  k = 1 is a
     single swing, k = 2 a back-swing first (the target lies beyond the
     reach of one swing from rest, about twice the triangle's extent
     towards it), k = 3 two pumps;
   - a continuation in the target distance: the targets pulled towards the
     start by lambda = 0.5, 0.75 and back to 1, each solve starting from
     the previous one (the bounds change, the solver is not rebuilt).

   Each swing guess is solved first on a coarse grid
   (``COARSE_NODES_PER_SEGMENT`` = 12 intervals per leg, each IPOPT
   iteration about a third of the cost), and the fine program starts from
   that motion and its multipliers (fewer iterations than from the guess:
   docs/point-to-point.md, "Speed").

2. **Verification and refinement.**  The result is checked by the verifier
   at the output rate (:func:`planner.solve.check`).  The program starts
   with the tensions, plane Pi and the winch speed and acceleration, and
   the other groups only where the guess comes near them
   (:meth:`PointToPointProblem.screen`: their rows cost the most, and
   rarely bind); a group the motion violates is added.  A group violated
   between the grid nodes gets a larger back-off, or, for a large
   violation, a grid twice as fine, and on the finest grid (80 intervals
   per leg) the violated group checked at the interval midpoints too
   (:data:`planner.optimize.transcription.refine.POINT_TO_POINT`).  The program is then
   solved again from the previous solution, up to ``refinements`` times.

3. **Min-jerk** / **max-margin** (the other objectives), at a fixed total
   time ``time_factor`` (1.2) times the min-time duration, the split
   between the legs free: minimise integral |j|^2, or maximise the smallest
   tension margin min_i,t min(tau_i - tau_min, tau_max - tau_i) (an extra
   variable below every margin, plus the same tiny jerk regularisation).
   They start from the min-time motion stretched in time.  Max-margin is
   capped by the static margin at the two rest ends.

When no start gives a verified motion, the failure names the constraint that
blocks: the attempt closest to feasible (smallest constraint violation) is
evaluated as a trajectory and checked by the verifier, whose first violation
gives the constraint, cable and time.  Targets that violate a position
constraint by themselves (cable length, plane Pi, quadric Sigma,
interference) are rejected before any solve.

How it is built
---------------
One module a job, :class:`PointToPointProblem` (:mod:`.problem`) the thin
coordinator that runs them in order:

- :mod:`.settings`: the grids, IPOPT options, weights and the default
  transcription;
- :mod:`.stops`: the stops checked before any solve;
- :mod:`.program`: the program (transcription, stops fixed, objective,
  programs kept for reuse, the groups a guess screens in);
- :mod:`.starts`: where the solves start (coarse solves, warm starts, restarts,
  the continuation);
- :mod:`.solving`: one start's verified solves and the iteration budget;
- :mod:`.search`: the order of the starts, then the other objectives;
- :mod:`.report`: the whole motion and the :class:`Result` of a plan.
"""

from __future__ import annotations

from ..attempts import Attempt
from ..swings import SwingGuess, half_swing_time, stretched, swing_guess
from .problem import PointToPointProblem, plan_point_to_point
from .settings import (COARSE_NODES_PER_SEGMENT, CONTINUATION, HALF_SWINGS, JERK_WEIGHT,
                       NEAR_OPTIMUM_OPTIONS, NODES_PER_SEGMENT, POSITION_CONSTRAINTS,
                       RESTART_ITERATIONS, TIME_FACTOR, WARM_NEAR_OPTIMUM,
                       default_transcription)

# The guesses and the attempts live in their own modules; their public names
# stay importable from here, where they were first.
__all__ = ["Attempt", "COARSE_NODES_PER_SEGMENT", "CONTINUATION", "HALF_SWINGS", "JERK_WEIGHT",
           "NEAR_OPTIMUM_OPTIONS", "NODES_PER_SEGMENT", "POSITION_CONSTRAINTS",
           "PointToPointProblem", "RESTART_ITERATIONS", "SwingGuess", "TIME_FACTOR",
           "WARM_NEAR_OPTIMUM", "default_transcription", "half_swing_time",
           "plan_point_to_point", "stretched", "swing_guess"]
