"""The in-memory forms of the streamed simulation (:func:`planner.simulate.simulate_stream`):
:func:`simulate_cases`, several parameter sets over CSV columns in memory,
and :func:`simulate`, one."""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional, Sequence

from numpy.typing import ArrayLike

from .case import Case
from .outcome import SimResult
from .rows import array_source
from .stream import DEFAULT_TOLERANCE, simulate_stream

if TYPE_CHECKING:
    from ..robot.robot import Robot


def simulate_cases(robot: Robot, rows: dict, cases: Sequence[Case],
                   tolerance: float = DEFAULT_TOLERANCE,
                   dt: Optional[float] = None, slack_tension: float = 0.0,
                   window_rows: Optional[int] = None, playback: Optional[str] = None) -> list:
    """Simulate one CSV for several parameter sets at once (vectorised).

    Every case gets the same time step (the smallest any case needs), so a
    batch of B cases costs little more than one.  The run streams
    (:func:`simulate_stream`) over the columns in memory.

    Parameters
    ----------
    robot : Robot
        The robot the CSV was planned for (its geometry and mass).
    rows : dict of str -> ndarray, shape (N,)
        CSV columns (:func:`planner.read_csv`); rows at t_k = k / rate, the
        first at rest.
    cases : sequence of Case
        From :meth:`Case.of`.
    tolerance : float
        Largest |p_sim - p_plan| still called on the plan, m.
    dt : float, optional
        Integration step, s; default from the cable modes
        (:mod:`planner.simulate`).  Rounded down to divide the row interval.
    slack_tension : float
        A cable counts as slack while its tension is <= this, N (default 0:
        no tension at all).
    window_rows : int, optional
        Rows integrated at a time (:func:`simulate_stream`).
    playback : str, optional
        How the drive plays the rows (:data:`planner.robot.hardware.PLAYBACKS`):
        ``cubic``, a cubic Hermite through (theta, omega) of each row pair;
        ``linear``, straight lines between the thetas (omega unread, the
        speed piecewise constant).  Default the robot's ``winch.playback``.

    Returns
    -------
    list of SimResult
        One per case, in order.

    Raises
    ------
    ValueError
        For a CSV that does not fit the robot or does not start at rest,
        or a step at which the integrator would be unstable.
    """
    return simulate_stream(robot, array_source(rows), cases, tolerance, dt, slack_tension,
                           window_rows, playback)


def simulate(robot: Robot, rows: dict, com_offset: Optional[ArrayLike] = None,
             stiffness: Optional[ArrayLike] = None, length_error: Optional[ArrayLike] = None,
             damping: Optional[float] = None, lag: Optional[float] = None,
             tolerance: float = DEFAULT_TOLERANCE, inertia: Optional[ArrayLike] = None,
             dt: Optional[float] = None, initial_velocity: ArrayLike = (0.0, 0.0, 0.0),
             initial_angular_velocity: ArrayLike = (0.0, 0.0, 0.0),
             slack_tension: float = 0.0, mass: Optional[float] = None,
             playback: Optional[str] = None) -> SimResult:
    """Play CSV rows on the elastic-cable model of :mod:`planner.simulate`.

    Parameters
    ----------
    robot : Robot
        The robot the CSV was planned for.
    rows : dict of str -> ndarray, shape (N,), or callable
        The CSV's columns (:func:`planner.read_csv`): rows at t_k = k / rate
        from t = 0; t, x..az, rho_*, theta_*, omega_*, tau_* used.  Or a
        source of :func:`simulate_stream` (:func:`csv_source`: the file
        read in chunks, in flat memory).
    com_offset : array_like, shape (3,), optional
        Real centre of mass minus P, body frame (= world at the planned
        orientation), m.  Default ``robot.com_offset``.
    stiffness : float or array_like, shape (6,), optional
        Axial stiffness EA of each simulated cable, N; default
        ``robot.elasticity.stiffness`` (the cables' assembly): another value
        is a model error.
    length_error : array_like, shape (6,), optional
        Added to each cable's unstretched length, m (positive: slacker), e.g.
        ``(+e/2, -e/2, 0, 0, 0, 0)`` for a mismatch e inside pair 12.
    damping : float, optional
        Damping ratio zeta of the axial mode (beta = 2 zeta / omega_ax); 0
        for none.  Default ``robot.elasticity.damping``.
    lag : float, optional
        Time constant of a first-order winch tracking lag, s; None or 0: none.
    tolerance : float
        Largest |p_sim - p_plan| still on the plan, m (:data:`DEFAULT_TOLERANCE`).
    inertia : array_like, shape (3, 3), optional
        About the real centre of mass, body axes, kg m^2; default ``robot.inertia``.
    dt : float, optional
        Integration step, s; default from the cable modes (:mod:`planner.simulate`).
    initial_velocity, initial_angular_velocity : array_like, shape (3,)
        Added to the rest start: G's velocity (m/s, world), body rates (rad/s).
    slack_tension : float
        A cable is slack while its tension is <= this, N.
    mass : float, optional
        The real platform mass, kg (the plan was made for ``robot.mass``);
        the default inertia scales with it.
    playback : str, optional
        How the drive interpolates between rows, ``cubic`` or ``linear``
        (:func:`simulate_stream`); default the robot's ``winch.playback``.

    Returns
    -------
    SimResult
    """
    case = Case.of(robot, com_offset, stiffness, length_error, damping, lag, inertia,
                   initial_velocity, initial_angular_velocity, mass)
    source = rows if callable(rows) else array_source(rows)
    return simulate_stream(robot, source, [case], tolerance, dt, slack_tension,
                           playback=playback)[0]
