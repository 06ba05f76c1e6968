"""CasADi transcriptions of the motion of P, shared by the planners.

A transcription is a strategy object (as rockit's ``MultipleShooting(N=...)``):
the planner chooses one and passes it in; :meth:`JerkTranscription.transcribe`
turns a robot and a number of segments into a :class:`JerkProgram`, a
nonlinear program that holds the dynamics and the path constraints of the
robot, and nothing else.  Boundary conditions (rest at the ends, zero
velocity at targets, periodicity) and the objective belong to the motion
planner that uses the program: a point-to-point motion fixes states with
:meth:`JerkProgram.fix`; a periodic optimiser would add
``prog.subject_to(prog.X[:, -1] - prog.X[:, 0])`` and leave the ends free.

The modules: ``options`` (:class:`JerkTranscription`), ``program``
(:class:`JerkProgram`: variables, stage functions, the planner's rows,
boundary conditions), ``solving`` (its IPOPT solvers, the solve, what a
solution violates), ``starting_points`` (initial vectors, a solution carried to
another grid), ``rows`` (:class:`PathRows`, one check point's constraints),
``jerk_flow`` (the exact flow, :class:`JerkTrajectory`), ``solution``
(:class:`Solution`, :class:`Multipliers`), ``cache`` (programs kept for
reuse) and ``refine`` (the verify-and-refine loop and its two presets).

The C2 jerk transcription
-------------------------
State x = (p, v, a) in R^9 (m, m/s, m/s^2), control the jerk j (m/s^3),
piecewise constant.  The motion is split into ``S`` segments (the legs of a
point-to-point motion), each of duration T_s (s, a decision variable) cut
into ``n`` equal intervals of h_s = T_s / n.  The triple integrator is
discretised exactly (multiple shooting on its closed-form flow):

    p+ = p + v h + a h^2 / 2 + j h^3 / 6
    v+ = v + a h + j h^2 / 2
    a+ = a + j h

Consecutive segments share their joint node, so p, v and a are continuous
everywhere (the motion is C2, the tensions continuous) and the jerk is
bounded and piecewise constant, as a winch that cannot step its torque needs.

Path constraints come from the same definitions as the verifier's
(:func:`planner.robot.kinetostatics.symbolic`, :func:`planner.robot.winch.symbolic_rates`)
and are imposed at ``samples_per_interval`` equally spaced points of every
interval (default 2: each node and each interval midpoint, where p, v, a are
the exact flow), and at the last node:

========================  ==================================================
``tension``               tau_min + b_tau <= tau_i <= tau_max - b_tau
``singularity_plane``     h >= singularity_margin + b_len (h: depth below Pi)
``cable_length``          rho_min + b_len <= rho_k <= rho_max - b_len
``constraint_singularity`` kappa^2 >= (constraint_margin + b_kappa)^2
``winch_speed``           |c rho_k'| <= (1 - b_w) max_speed
``winch_acceleration``    |c rho_k''| <= (1 - b_w) max_acceleration
``winch_jerk``            |c rho_k'''| <= (1 - b_w) max_jerk, also at the
                          end of each interval (the next node's state, equal
                          to the flow at a solution, with that interval's jerk)
========================  ==================================================

with c = gear_ratio / r_eff (:func:`planner.robot.winch.motor_scale`).  The winch
rows are divided by their limits (IPOPT sees |c rho_k'| / max_speed <= 1 - b_w):
in rad/s at the motor their gradients are 10-100 times those of the tension
rows, which costs IPOPT a third more iterations (docs/point-to-point.md,
"Speed"); :meth:`JerkProgram.violations` reports them in their units again.  For a
special layout (Sec. 4) the two cables of a pair carry sigma tau_tot and
(1 - sigma) tau_tot with a constant sigma, so one row per pair (the smaller
of the two tensions, with the upper bound scaled by their ratio) states both
cables' limits exactly; two identical rows would make the constraint
Jacobian rank-deficient.  With an uncertainty set on the robot the rows are
the least tensions over it (>= tau_min + b_tau) and the greatest (<= tau_max
- b_tau), six each (:func:`planner.robot.kinetostatics.symbolic`).

Back-offs.  The verifier samples the motion at the output rate, between the
check points too.  Every quantity above is smooth on an interval (p is a
cubic, a is linear in t), so between two check points dt = h / m apart it
can undershoot the straight line between them by at most
dt^2 / 8 max |d^2 q / dt^2|.  The back-offs b (``tension_backoff`` in N,
``length_backoff`` in m, ``kappa_backoff``, ``winch_backoff`` as a fraction
of each limit) cover that gap: the default 0.05 N covers |d^2 tau / dt^2| up
to 4000 N/s^2 at dt = 0.01 s.  The planners verify every result at the
output rate and tighten the back-off when the check fails.  Cable
interference (a non-smooth segment distance) is left to the verifier; for
layouts with the A_i on one plane and the B_i on a parallel one (Sec. 6, the
Sec. 7 robot) it can only happen on Pi, which the ``singularity_plane`` rows
keep away.

Variables are scaled (p by 1 m, v by 1 m/s, a by g, j by 10 g/s, T by 1 s)
so that IPOPT sees numbers of order one.  The dynamics and path rows of
one interval are one SX function of its 22 scaled variables (the two nodes,
the jerk, the segment duration), applied at every interval; its Jacobian and
weighted Hessian are derived once and scattered into the program's sparse
matrices (:mod:`planner.optimize.stagewise`).  What building a program and
an IPOPT iteration cost, and where the time goes: docs/point-to-point.md,
"Speed".

Cost.  Per check point the rows cost, in Hessian operations: tensions ~600
(special layout, 3 rows), plane 0, cable lengths ~140, Sigma ~400, winch
speed ~420, acceleration ~1160, jerk ~2000; rows at the interval midpoints
(``samples_per_interval=2``) also depend on h through the flow and cost
about three times more.  Planners therefore check at the nodes with a
back-off and leave out the groups that cannot bind, and let the verifier
tell them when to add a group, raise a back-off or refine the grid.
``fine_groups`` checks chosen groups half-way between the check points as
well, and only those: the point-to-point planner's last refinement, on its
finest grid, for the group the motion dips through between the nodes
(the tensions of a far swing).
"""

from .jerk_flow import JerkTrajectory, flow, node_times
from .options import JerkTranscription
from .program import JerkProgram
from .rows import BASE_GROUPS, GROUPS, PathRows
from .solution import Multipliers, Solution
from .solving import IPOPT_OPTIONS, WARM_OPTIONS

__all__ = ["BASE_GROUPS", "GROUPS", "IPOPT_OPTIONS", "WARM_OPTIONS", "JerkProgram",
           "JerkTrajectory", "JerkTranscription", "Multipliers", "PathRows", "Solution",
           "flow", "node_times"]
