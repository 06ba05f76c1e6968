"""The streamed simulation: the start state and the step of a run, the
records it keeps, and :func:`simulate_stream`, from rest or on from a
checkpoint (:mod:`.checkpoint`); its in-memory forms :func:`simulate_cases`
and :func:`simulate` are in :mod:`.inmemory`."""

from __future__ import annotations

import copy
import math
from types import SimpleNamespace
from typing import TYPE_CHECKING, Callable, Optional, Sequence

import numpy as np

from ..files import bounds
from ..robot.elastic import damping_time, home_command, home_state
from ..robot.hardware import PLAYBACKS
from .case import Case
from .checkpoint import Checkpoint, StepChanged
from .kernel import RENORM_ROWS, Integrator
from .model import Model
from .outcome import SimResult, SlackEvent, verdict
from .rotation import quat_to_matrix, roll_pitch_yaw
from .lag import Lag
from .rows import Overview, commanded_windows, stack_columns
from .simrecord import Figures, Series, SlackRuns
from .startstate import case_start

if TYPE_CHECKING:
    from ..robot.robot import Robot

#: Default tracking tolerance |p_sim - p_plan|, m: 10 mm, the size of the
#: largest tracking error the paper's prototype showed (12 mm, Sec. 7).
DEFAULT_TOLERANCE = 0.01

#: omega_max * dt of the default step (see :mod:`planner.simulate`).
STEP_FACTOR = 0.5

#: The step is refused above this omega_max * dt (velocity Verlet is stable
#: below 2).
STABILITY_LIMIT = 1.8

#: 2 zeta_max omega_max dt of the default step: the decay rate of the
#: highest mode (its damping ratio zeta_max = beta omega_max / 2) times the
#: step, at most this (see :mod:`planner.simulate`).
DAMPING_STEP_FACTOR = 0.5

#: Largest |v| (m/s) and |a| (m/s^2) component of the CSV's first row.
REST_TOL = 1e-6

#: Integration steps x cases of one window of a streamed simulation (its
#: rows: a multiple of :data:`RENORM_ROWS`); about 0.4 kB a step and case
#: while the window is integrated.
WINDOW_STEPS = 1 << 16

#: Rows of the first window of a run that may stop early (``stop_below`` of
#: :func:`simulate_stream`), each next one twice as long up to the default:
#: a run that fails early integrates at most this many rows past its low
#: tension, one that holds about as many windows as a run that may not stop.
STOP_WINDOW_ROWS = RENORM_ROWS


def _window_sizes(rows: int, grow: bool):
    """The rows of the windows in turn (:func:`planner.simulate.rows.windows`):
    ``rows`` each, or with ``grow`` :data:`STOP_WINDOW_ROWS`, twice as many,
    ... up to ``rows`` (the last one repeated)."""
    if not grow:
        return rows
    sizes = [min(STOP_WINDOW_ROWS, rows)]
    while sizes[-1] < rows:
        sizes.append(min(2 * sizes[-1], rows))
    return sizes

#: The pair (0, 1, 2) of each cable.
_PAIR_OF = np.arange(6) // 2


def _window_rows(n_sub: int, cases: int) -> int:
    """Rows of a window: :data:`WINDOW_STEPS` steps over every case, a
    multiple of :data:`RENORM_ROWS` rows."""
    return RENORM_ROWS * max(1, WINDOW_STEPS // (RENORM_ROWS * n_sub * cases))


def too_long(rows: int, substeps: float) -> str:
    """The refusal of a CSV whose simulation exceeds the step limit."""
    return (f"{rows} rows x {substeps} integration steps per row: the elastic simulation "
            f"would take {(rows - 1) * substeps:.3g} steps, more than the limit "
            f"{bounds.MAX_SIMULATION_STEPS:.0e} (planner.files.bounds.MAX_SIMULATION_STEPS); "
            "shorten the motion or lower output.rate (planner check --no-simulate checks "
            "it without simulating)")


def _start_states(robot, model, first):
    """Start state of every case from the CSV's first row ``first`` (p, v, a,
    cmd of :class:`Overview`): (x0 (B, 3), q0 (B, 4), nu0 (B, 6), the
    assembly offsets of the unstretched lengths (B, 6), m, the equilibrium
    residuals, omega_max and omega_axial (B,), rad/s); sets ``model.beta``."""
    # Assembly: cable i is cut so that the robot rests at home in static
    # equilibrium with the planned stiffness, L0_i(home) = rho(home) /
    # (1 + tau_i(home) / EA_i); the drum then moves both cables of its pair
    # by r_eff theta from there (:mod:`planner.simulate`).
    nb = model.shape
    _, _, l0_home = home_state(robot)
    offset = (l0_home - home_command(robot)[_PAIR_OF])[None, :] \
        + np.array([c.length_error for c in model.cases])               # (B, 6)
    at_rest = max(np.abs(first["v"]).max(), np.abs(first["a"]).max()) <= REST_TOL
    x0, q0 = np.empty((nb, 3)), np.empty((nb, 4))
    residuals, omega_max, omega_ax = [], np.empty(nb), np.empty(nb)
    betas: dict = {}                 # the cases' beta by (EA, zeta): few distinct ones
    for k in range(nb):
        # hanging still in its own static equilibrium, or moving as the first
        # row says with the plan's attitude (remembered: :mod:`.startstate`)
        x0[k], q0[k], res, omega_max[k], omega_ax[k] = case_start(
            model, k, first["p"], first["cmd"][_PAIR_OF] + offset[k], at_rest)
        residuals.append(res)
        case = model.cases[k]
        key = (np.asarray(case.stiffness, dtype=float).tobytes(), case.damping)
        if key not in betas:
            betas[key] = damping_time(robot, case.stiffness, case.damping)
        model.beta[k, 0] = betas[key]
    v_start = np.zeros(3) if at_rest else first["v"]
    nu0 = np.array([np.r_[v_start + c.initial_velocity, c.initial_angular_velocity]
                    for c in model.cases])
    return x0, q0, nu0, offset, residuals, omega_max, omega_ax


def _step_size(overview, h, omega_max, dt, beta=0.0):
    """(dt, steps per row, omega_bound): the step from the cable modes
    (:mod:`planner.simulate`) and their damping (``beta``, s, (B,): each
    case's Kelvin-Voigt time, whose highest mode decays at beta omega_max^2),
    a divisor of the row interval h; ValueError when the run would exceed
    the step limit or be unstable."""
    shrink = float(np.max(overview.first["cmd"] / overview.cmd_min))
    omega_bound = float(np.max(omega_max) * math.sqrt(shrink))
    if dt is None:
        dt = STEP_FACTOR / omega_bound
        decay = float(np.max(np.asarray(beta) * np.asarray(omega_max) ** 2)) * shrink
        if decay * dt > DAMPING_STEP_FACTOR:
            dt = DAMPING_STEP_FACTOR / decay
    n_sub = max(1, int(math.ceil(h / float(dt) - 1e-9)))
    dt = h / n_sub
    if (overview.rows - 1) * n_sub > bounds.MAX_SIMULATION_STEPS:
        raise ValueError(too_long(overview.rows, n_sub))
    if omega_bound * dt > STABILITY_LIMIT:
        raise ValueError(f"dt = {dt:.3g} s is too long for cable modes up to {omega_bound:.4g} "
                         f"rad/s (omega dt = {omega_bound * dt:.3g} > {STABILITY_LIMIT}); "
                         f"use dt <= {STEP_FACTOR / omega_bound:.3g} s")
    return dt, n_sub, omega_bound


class _Records:
    """What a streamed run keeps of every case (:mod:`planner.simulate.simrecord`):
    the plan's and each case's series, figures and slack runs."""

    #: Columns of a case's series: p (3), error, quaternion (4), rpy (3),
    #: tilt, angular velocity (3), tensions (6), min tension, energy.
    LAYOUT = {"p": slice(0, 3), "error": 3, "quaternion": slice(4, 8), "rpy": slice(8, 11),
              "tilt": 11, "angular_velocity": slice(12, 15), "tensions": slice(15, 21),
              "min_tension": 21, "energy": 22}

    def __init__(self, model, rows, tolerance, slack_tension):
        self.model = model
        self.plan = Series(rows, 9)                     # p_plan (3), tau_plan (6)
        self.series = [Series(rows, 23) for _ in model.cases]
        self.figures = [Figures(tolerance) for _ in model.cases]
        self.slack = [SlackRuns(slack_tension) for _ in model.cases]

    def add_steps(self, times, tension, upper=None) -> None:
        """Tensions (S, B, 6), N, at the steps ``times`` (S,), s; ``upper``,
        where the tension steps at a step (:func:`_one_sided`), the higher
        side, for the peak (``tension`` is the lower)."""
        for k in range(self.model.shape):
            self.figures[k].add_steps(times, tension[:, k])
            if upper is not None:
                self.figures[k].add_steps(times, upper[:, k])
            self.slack[k].add(times, tension[:, k])

    def add_rows(self, cols, x, q, nu, tension, l0) -> None:
        """The next rows: the CSV's columns ``cols`` (R,), the state x (R, B,
        3), q (R, B, 4), nu (R, B, 6), tensions (R, B, 6) N and unstretched
        lengths l0 (R, B, 6) m there."""
        t = cols["t"]
        p_plan = stack_columns(cols, ("x", "y", "z"))
        tau_plan = stack_columns(cols, [f"tau_{i}" for i in range(1, 7)])
        self.plan.add(t, np.concatenate([p_plan, tau_plan], axis=1))
        energy = self.model.energy(x, q, nu[..., :3], nu[..., 3:], l0)
        block = np.empty((len(t), 23))
        for k in range(self.model.shape):
            rot = quat_to_matrix(q[:, k])
            block[:, 0:3] = x[:, k] - rot @ self.model.delta[k]
            block[:, 3] = np.linalg.norm(block[:, 0:3] - p_plan, axis=1)
            block[:, 4:8] = q[:, k]
            block[:, 8:11] = roll_pitch_yaw(q[:, k])
            block[:, 11] = np.arccos(np.clip(rot[:, 2, 2], -1, 1))
            block[:, 12:15] = nu[:, k, 3:]
            block[:, 15:21] = tension[:, k]
            block[:, 21] = tension[:, k].min(axis=1)
            block[:, 22] = energy[:, k]
            rotation = 2 * np.arccos(np.clip(np.abs(q[:, k, 0]), 0, 1))
            self.figures[k].add_rows(t, block[:, 3], block[:, 11], rotation, block[:, 8:11],
                                     tension[:, k], tau_plan)
            self.series[k].add(t, block)

    def lowest(self) -> float:
        """The smallest tension of every case's rows so far, N."""
        return min(f.values["min_tension"] for f in self.figures)

    def cut(self) -> None:
        """End every series at the rows recorded so far."""
        for series in [self.plan, *self.series]:
            series.cut()

    def results(self, robot, settings, tolerance, stopped=None) -> list:
        """One :class:`SimResult` per case; ``stopped``, the time a run
        stopped early was stopped at (s), is added to each case's settings."""
        t, plan = self.plan.finish()
        out = []
        for k, case in enumerate(self.model.cases):
            if stopped is not None:
                settings[k]["stopped_at"] = stopped
            _, s = self.series[k].finish()
            cols = {name: s[:, where] for name, where in self.LAYOUT.items()}
            fig = self.figures[k]
            slack = [SlackEvent(*e) for e in self.slack[k].finish()]
            ok, message = verdict(fig, slack, robot.limits.tension[1])
            out.append(SimResult(t=t, p_plan=plan[:, 0:3], tensions_plan=plan[:, 3:9],
                                 slack=slack, tolerance=float(tolerance), ok=ok,
                                 message=message, case=case, settings=settings[k],
                                 figures=dict(fig.values), bin_rows=self.plan.bin, **cols))
        return out


def _one_sided(model, tension, l0, shift, jump):
    """The tensions (lower, upper), (M, B, 6), N, on either side of steps
    where the unstretched length l0 (M, B, 6), m, has a kink: its rate steps
    by ``jump`` (m/s) there (the ``linear`` playback at a row).

    The steps ran on the command's mean over the step's Verlet cell, l0 +
    ``shift`` (shift = dt jump / 8) and the mean rate, so that the impulse
    of the cell is exact; ``tension`` is what they gave.  The tension law
    T = k (L - l0) + beta k (L' - l0'), k = EA / l0, while T > 0, turns it
    into the tension at the step itself on either side of the kink:
    (l0 + shift) / l0 T + k shift -+ beta k |jump| / 2, clipped at 0.  Where
    the steps gave 0 (slack) both sides are 0."""
    k = model.ea[None] / l0
    half = 0.5 * model.beta[None] * k * np.abs(jump)
    base = (l0 + shift) / l0 * tension + k * shift
    taut = tension > 0
    return (np.where(taut, np.maximum(base - half, 0.0), 0.0),
            np.where(taut, np.maximum(base + half, 0.0), 0.0))


def _lengths(cmd, cmd_dot, jump, lags, offset) -> tuple:
    """Each case's unstretched lengths l0 (M, B, 6), m, their rates (m/s)
    and rate steps at rows (m/s, None without ``jump``) at M steps, from
    the drum commands ``cmd``, ``cmd_dot`` and ``jump`` (M, 3) through each
    case's winch lag (``lags``, None for none) and assembly ``offset`` (B, 6)."""
    nb = len(lags)
    l0, l0_dot = np.empty((len(cmd), nb, 6)), np.empty((len(cmd), nb, 6))
    steps = np.zeros_like(l0) if jump is not None else None
    for k, lag in enumerate(lags):
        lw, lw_dot = (cmd, cmd_dot) if lag is None else lag(cmd)
        l0[:, k] = lw[:, _PAIR_OF] + offset[k]
        l0_dot[:, k] = lw_dot[:, _PAIR_OF]
        if steps is not None and lag is None:         # a lag's output rate is continuous
            steps[:, k] = jump[:, _PAIR_OF]
    if np.any(l0 <= 0):
        raise ValueError("an unstretched cable length reaches zero: check length_error")
    return l0, l0_dot, steps


def _run_windows(robot, model, source, start, rows_w, records, playback="cubic", since=None,
                 keep=None, stop_below=None):
    """Integrate the CSV window by window (``rows_w`` rows each, or those
    sizes in turn: :func:`planner.simulate.rows.windows`) from the
    start state ``start`` = (x0, q0, nu0, offset, dt, n_sub), feeding
    ``records``; the winch command between rows as ``playback``
    (:func:`planner.simulate.rows.command`).  Returns the time of the last
    row integrated when a window ends with a case's smallest row tension
    below ``stop_below`` (N), the run stopped there, else None.

    With ``linear`` the command's rate steps at every row: each window is
    read with the row after it (the rate at its last row is the mean of the
    intervals on either side, whichever window holds the next one), and at
    the rows of a case without a lag the length has a kink: the step there
    runs on the command's mean over its Verlet cell, and records the lower
    of the two one-sided tensions, the peak the higher (:func:`_one_sided`).
    A lag's output is smooth enough (its rate is continuous).  ``since``,
    ``keep``: :func:`simulate_stream`'s (``start[6]``, the run's set-up)."""
    x0, q0, nu0, offset, dt, n_sub = start[:6]
    h = dt * n_sub
    lags = [None if c.lag is None else Lag(dt, c.lag) for c in model.cases]
    run = Integrator(model, dt, n_sub)
    row, low = 0, np.full(3, np.inf)
    if since is not None:
        run.state, run.step, lags, low = since.resumed()
        row = since.row
    for cols, (cmd, cmd_dot, jump) in commanded_windows(robot, source(), rows_w, h, n_sub,
                                                        playback):   # (M + 1, 3)
        new = slice(0 if run.state is None else 1, None)                # steps not run yet
        l0, l0_dot, steps = _lengths(cmd[new], cmd_dot[new],
                                     None if jump is None else jump[new], lags, offset)
        if run.state is None:
            tension = run.start(x0, q0, nu0, l0[0], l0_dot[0])
            records.add_steps(np.zeros(1), tension[None])
            records.add_rows({c: v[:1] for c, v in cols.items()}, x0[None], q0[None],
                             nu0[None], tension[None], l0[:1])
            l0, l0_dot = l0[1:], l0_dot[1:]
            steps = None if steps is None else steps[1:]
        step0 = run.step
        upper = None
        if steps is not None and np.any(steps):
            shift = (0.125 * dt) * steps
            rec_x, rec_q, rec_nu, tension = run.advance(l0 + shift, l0_dot)
            tension, upper = _one_sided(model, tension, l0, shift, steps)
        else:
            rec_x, rec_q, rec_nu, tension = run.advance(l0, l0_dot)
        records.add_steps((step0 + 1 + np.arange(len(tension))) * dt, tension, upper)
        records.add_rows({c: v[1:] for c, v in cols.items()}, rec_x, rec_q, rec_nu,
                         tension[n_sub - 1::n_sub], l0[n_sub - 1::n_sub])
        row, low = row + len(cols["t"]) - 1, np.minimum(low, cmd[::n_sub].min(axis=0))
        if keep is not None:
            keep.append(Checkpoint(row, float(cols["t"][-1]), run.state.copy(), run.step,
                                   tuple(copy.deepcopy(lags)), low.copy(), start[6]))
        if stop_below is not None and records.lowest() < stop_below:
            records.cut()
            return float(cols["t"][-1])
    return None


def resolve_playback(robot: Robot, playback: Optional[str] = None) -> str:
    """``playback``, else the robot's ``winch.playback`` (``cubic`` without
    a winch); ValueError for a name not in :data:`planner.robot.hardware.PLAYBACKS`."""
    if playback is None:
        playback = getattr(robot.winch, "playback", "cubic")
    if playback not in PLAYBACKS:
        raise ValueError(f"playback must be one of {', '.join(PLAYBACKS)}, got {playback!r}")
    return playback


def simulate_stream(robot: Robot, source: Callable, cases: Sequence[Case],
                    tolerance: float = DEFAULT_TOLERANCE, dt: Optional[float] = None,
                    slack_tension: float = 0.0, window_rows: Optional[int] = None,
                    playback: Optional[str] = None, keep: Optional[list] = None,
                    since: Optional[Checkpoint] = None,
                    stop_below: Optional[float] = None) -> list:
    """Simulate a CSV for several parameter sets, window by window.

    Two passes over ``source``: one checks every row and finds what the step
    needs, one integrates ``window_rows`` rows at a time, its state carried
    over, in flat memory (docs/simulation.md, "Streamed, window by window").

    Parameters
    ----------
    robot : Robot
    source : callable
        Each call returns an iterator of dicts of CSV columns (R,), the rows
        in order (:func:`array_source`, :func:`csv_source`).
    cases : sequence of Case
    tolerance, dt, slack_tension, playback
        As in :func:`simulate_cases` (this with the columns in memory).
    window_rows : int, optional
        Rows integrated at a time, a multiple of :data:`RENORM_ROWS`; default
        :data:`WINDOW_STEPS` steps over every case (with ``stop_below``,
        :data:`STOP_WINDOW_ROWS` first, twice as many each window up to that).
    keep, since : optional
        :mod:`planner.simulate.checkpoint`: a list to append a checkpoint
        to at every window's end; one to go on from (``source`` then gives
        the rows from its row on, the results the rows after it).
    stop_below : float, optional
        N: end the run after the first window that leaves a case's smallest
        row tension below it, for a verdict that only asks whether a run
        fell that low (:meth:`planner.backoff.Backoff.stop_below`); each result
        then holds the rows up to there, ``settings["stopped_at"]`` their end.

    Returns
    -------
    list of SimResult
        One per case, in order.  A run longer than :data:`~.simrecord.SERIES_ROWS`
        rows keeps min/max envelopes of its series (``bin_rows`` > 1).

    Raises
    ------
    ValueError
        As :func:`simulate_cases`; from a file source, its reader's errors.
    StepChanged
        When the rows after ``since`` need another step: play the run whole.
    """
    playback = resolve_playback(robot, playback)
    overview, h = _first_pass(robot, source, playback, None if since is None else since.time)
    model = Model(robot, cases)
    start, setup, omega_bound = _set_up(robot, model, overview, h, dt, window_rows, playback,
                                        since)
    settings = _settings(model, overview.rows, h, setup, omega_bound, slack_tension)
    records = _Records(model, overview.rows - (since is not None), tolerance, slack_tension)
    sizes = _window_sizes(setup.window_rows, stop_below is not None and not window_rows)
    stopped = _run_windows(robot, model, source,
                           (*start, setup.offset, setup.dt, setup.n_sub, setup),
                           sizes, records, playback, since, keep, stop_below)
    return records.results(robot, settings, tolerance, stopped)


def _set_up(robot, model, overview, h, dt, window_rows, playback, since) -> tuple:
    """(the start state x0, q0, nu0, the run's set-up of its checkpoints
    with its step ``dt``, ``n_sub`` and ``window_rows``, omega_bound) of a
    run of ``model`` whose rows the first pass read into ``overview`` (row
    interval h): from rest, or on from the checkpoint ``since`` (no start
    state then; sets ``model.beta``), whose step it keeps or refuses
    (:class:`~.checkpoint.StepChanged`)."""
    if window_rows is not None and (window_rows <= 0 or window_rows % RENORM_ROWS):
        raise ValueError(f"window_rows must be a positive multiple of {RENORM_ROWS}, "
                         f"got {window_rows!r}")
    if since is None:
        x0, q0, nu0, offset, residuals, omega_max, omega_ax = \
            _start_states(robot, model, overview.first)
        setup = SimpleNamespace(cases=list(model.cases), playback=playback,
                                first_cmd=overview.first["cmd"], offset=offset,
                                beta=model.beta[:, 0].copy(), omega_max=omega_max,
                                omega_axial=omega_ax, residuals=residuals)
        start, sized = (x0, q0, nu0), overview
    else:
        if not since.fits(model.cases, playback):
            raise ValueError("a checkpoint of other cases or another playback")
        setup, start = since.setup, (None, None, None)
        model.beta[:, 0] = setup.beta
        sized = SimpleNamespace(first={"cmd": setup.first_cmd}, rows=since.row + overview.rows,
                                cmd_min=np.minimum(since.cmd_min, overview.cmd_min))
    dt, n_sub, omega_bound = _step_size(sized, h, setup.omega_max, dt, model.beta[:, 0])
    if np.any(sized.cmd_min[_PAIR_OF] + setup.offset <= 0):
        raise ValueError("an unstretched cable length reaches zero: check length_error")
    if since is None:
        setup.dt, setup.n_sub = dt, n_sub
        setup.window_rows = window_rows or _window_rows(n_sub, model.shape)
    elif n_sub != setup.n_sub or abs(dt - setup.dt) > 1e-9 * setup.dt:
        raise StepChanged(f"the rows after t = {since.time:g} s need {n_sub} steps of "
                          f"{dt:.6g} s a row, not {setup.n_sub} of {setup.dt:.6g} s")
    return start, setup, omega_bound


def _first_pass(robot, source, playback, t0=None) -> tuple:
    """Every row of ``source`` read once: its :class:`Overview` and the row
    interval h, s; ``t0``, the first row's t when not 0 (s, a checkpoint's)."""
    overview = Overview(robot, playback)
    for cols in source():
        overview.feed(cols)
    return overview, overview.finish(t0 or 0.0)


def _settings(model, rows, h, setup, omega_bound, slack_tension) -> list:
    """Each case's ``settings`` of its :class:`SimResult`: the step and its
    bounds, the integrator, the playback, the case's modes and start (from
    the run's ``setup``, :func:`_set_up`)."""
    dt, n_sub = setup.dt, setup.n_sub
    common = {"dt": dt, "substeps": n_sub, "steps": (rows - 1) * n_sub,
              "row_interval": h, "omega_bound": omega_bound,
              "step_factor": omega_bound * dt,
              "integrator": "velocity Verlet, exponential-map attitude",
              "playback": setup.playback}
    return [dict(common, omega_axial=float(setup.omega_axial[k]),
                 omega_max=float(setup.omega_max[k]), beta=float(model.beta[k, 0]),
                 start_residual=setup.residuals[k], slack_tension=slack_tension)
            for k in range(model.shape)]
