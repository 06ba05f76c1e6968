"""Forward simulation: the rigid platform on six elastic, unilateral cables.

The planner (paper Secs. 3-4) assumes rigid cables and a centre of mass
exactly at P; the paper leaves their effect as future work (Sec. 8) and its
prototype tilted by up to 3 degrees (Sec. 7, Fig. 9).  This module plays an
exported CSV on a model without those two assumptions and reports how far
the platform leaves the plan, how much it rotates and whether a cable goes
slack.

The model
---------
- **Platform**: a rigid body of mass m (``robot.mass``) and inertia tensor I
  about its real centre of mass G (body frame; default
  :func:`planner.robot.robot.plate_inertia`).  G may sit off P: ``com_offset`` delta (body frame,
  m) puts it at G = P + R delta, R the platform's rotation; the attachment
  points stay at P + R b_i.  State: G (world), its velocity, the attitude as
  a unit quaternion q (scalar first, body to world) and the body angular
  velocity omega.
- **Cables**: straight, massless Kelvin-Voigt springs, stiffness
  k_i = EA / l0_i (l0_i the unstretched length), pulling only when
  stretched:

      T_i = max(0, k_i (s_i + beta s_i'))  if s_i = L_i - l0_i > 0,  else 0,

  with L_i = |a_i - B_i| the geometric length.  ``damping`` zeta is the
  damping ratio of the platform's axial (vertical bounce) mode at home,
  omega_ax = sqrt(k_z / m): beta = 2 zeta / omega_ax
  (:func:`planner.robot.elastic.damping_time`, the beta the exporter feeds
  forward; stiffness-proportional damping, so a mode of frequency omega gets
  zeta omega / omega_ax).
- **Winches**: each winch pays out its pair's commanded length
  l_k = l_k(home) + r_eff theta_k from the CSV's drum columns (cubic
  Hermite between rows, with l' = r_eff omega_k from the omega columns),
  both cables of a pair by the same amount, optionally through a
  first-order lag T_lag l_w' = l_cmd - l_w (integrated exactly for the
  Hermite command sampled at the integration step).  A CSV of
  ``planner plan`` has the stretch fed forward (:mod:`planner.robot.elastic`);
  one whose drum columns follow the geometric lengths plays them as they
  are.
- **Assembly**: the robot is assembled at its static equilibrium at home
  with the robot's (planned) stiffness: cable i's unstretched length there
  is L0_i(home) = rho_i(home) / (1 + tau_i(home) / EA_i); then
  L0_i(t) = L0_i(home) + (l_k(t) - l_k(home)) + e_i, e_i the per-cable
  ``length_error``.
- **Start**: when the CSV's first row is at rest, the platform starts at
  rest in its own static equilibrium under those lengths (found by
  Levenberg-Marquardt; with a CoM offset, a length error or another
  stiffness it is not exactly the planned pose), as a real platform hangs
  before the motion starts.  A moving first row starts the platform at
  that row's position and velocity, at the planned attitude, its cables
  stretched by the lengths the CSV commands there (which match its
  acceleration when the stretch was fed forward).

The integrator
--------------
Velocity Verlet (kick-drift-kick, symplectic for the conservative part):
half-step velocity kicks with the forces, a drift of G, the attitude
advanced by the exact exponential map of the half-step body rate w,
q <- q (x) [cos(|w| dt / 2), sin(|w| dt / 2) w / |w|] (so |q| = 1 to
rounding), the gyroscopic term w x I w explicit.  One force evaluation per step; no secular energy
drift with damping off (the energy error oscillates with an amplitude
~ (omega dt)^2 / 8 of the mode energy instead of growing, unlike explicit
RK4 which bleeds (omega dt)^6 / 72 of it per step); stable for
omega_max dt < 2.  The damping term uses the velocity predicted at the
new step (second order).

The step: the six rigid-body modes of the platform on its cables are found
at the start pose (linearised stiffness K by central differences,
eigenvalues of M^-1 K, M = diag(m, m, m, I)); omega_max, the highest, is
raised by sqrt(max l0(0) / l0(t)) for the stiffening of the shortest cable
along the motion, and dt is the largest step with omega_max dt <=
:data:`STEP_FACTOR` (= 0.5: 12.6 steps or more per period of the highest
mode, phase error (omega dt)^2 / 24 <= 1 %) that divides the CSV's row
interval, and also, for a heavily damped robot, with 2 zeta_max omega_max dt
<= :data:`DAMPING_STEP_FACTOR` (= 0.5), where zeta_max = beta omega_max / 2
is the highest mode's damping ratio under the stiffness-proportional
damper (a term of 0.72 gives the right smallest tension on p2p_single_sec7
at zeta 1 and 2, one of 1.43 a false slack: docs/simulation.md, "The
integrator and its step").  The axial
(vertical bounce) mode omega_ax = sqrt(K_zz / m) sets the damping.  For
the paper's experiment (EA = 100 kN, 2 kg, 1 kHz rows): omega_ax = 450.8
rad/s (71.7 Hz), omega_max = 698.4 rad/s, bound 722.9 rad/s, dt = 0.5 ms
(omega dt = 0.36); a step four times shorter changes the positions by
< 1e-9 m and the tensions by < 1e-5 N.

Streaming
---------
Every run streams (:func:`simulate_stream`): a first pass over the rows
checks them and finds the step; the second integrates them a window of
rows at a time (:data:`WINDOW_STEPS` steps over the cases; a multiple of
:data:`planner.simulate.kernel.RENORM_ROWS` rows, so the renormalisations fall where they would
in one pass), carrying the integrator's state, the winch lag filters and
the open slack runs over, so that any window gives the same run, bit for
bit (up to the order of one sum, the mean error).  The figures of the
verdict and the summary are taken while it streams
(:mod:`planner.simulate.simrecord`); the per-row series are kept whole up to
:data:`planner.simulate.simrecord.SERIES_ROWS` rows, as min/max envelopes beyond.
:func:`simulate_csv` reads the file in chunks (:func:`csv_source`), so its
memory does not grow with the rows; the work is bounded by
:data:`planner.files.bounds.MAX_SIMULATION_STEPS` (:func:`refuse_long_csv`).

Main entries: :func:`simulate_csv` (problem file + CSV), :func:`simulate`
(a robot and CSV columns), :func:`simulate_cases` (several parameter sets
at once, vectorised), :func:`simulate_stream` (the same from a source of
row chunks), :func:`tilt_sensitivity`, :func:`plot_simulation`.

Modules
-------
- :mod:`~planner.simulate.case`: :class:`Case`, one set of model parameters;
- :mod:`~planner.simulate.rotation`: the quaternions of the platform;
- :mod:`~planner.simulate.model`: the elastic 6-DOF model (numpy), the
  equilibrium a run starts from and the platform's modes;
- :mod:`~planner.simulate.kernel`: the integrator (compiled CasADi step map,
  numpy reference);
- :mod:`~planner.simulate.rows`: the CSV rows (sources, first pass, windows,
  the winch command between rows);
- :mod:`~planner.simulate.stream`: the streamed run, :func:`simulate_stream`,
  :func:`simulate_cases`, :func:`simulate`;
- :mod:`~planner.simulate.outcome`: :class:`SimResult`, the slack events, the
  verdict;
- :mod:`~planner.simulate.csvfile`: :func:`simulate_csv`,
  :func:`refuse_long_csv`;
- :mod:`~planner.simulate.sensitivity`: :func:`tilt_sensitivity`;
- the figures: :mod:`planner.plots.simulation`.
"""

from __future__ import annotations

from ..plots.simulation import CABLE_COLOURS, CABLE_STYLES, plot_sensitivity, plot_simulation
from .case import Case
from .csvfile import refuse_long_csv, simulate_csv
from .outcome import SimResult, SlackEvent
from .rotation import quat_to_matrix, roll_pitch_yaw
from .rows import GEOMETRY_TOL, STREAM_CHUNK, array_source, csv_source
from .sensitivity import Sensitivity, tilt_sensitivity
from .inmemory import simulate, simulate_cases
from .stream import (DEFAULT_TOLERANCE, REST_TOL, STABILITY_LIMIT, STEP_FACTOR, WINDOW_STEPS,
                     simulate_stream)

__all__ = ["CABLE_COLOURS", "CABLE_STYLES", "Case", "DEFAULT_TOLERANCE", "GEOMETRY_TOL",
           "REST_TOL", "STABILITY_LIMIT", "STEP_FACTOR", "STREAM_CHUNK", "Sensitivity",
           "SimResult", "SlackEvent", "WINDOW_STEPS", "array_source", "csv_source",
           "plot_sensitivity", "plot_simulation", "quat_to_matrix", "refuse_long_csv",
           "roll_pitch_yaw", "simulate", "simulate_cases", "simulate_csv", "simulate_stream",
           "tilt_sensitivity"]
