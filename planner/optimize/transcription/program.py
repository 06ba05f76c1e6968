"""The nonlinear program of the jerk transcription: its scaled variables,
the stage functions of the dynamics and path rows, the planner's
variables, constraints and objective, the boundary conditions."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional, cast

import numpy as np
from numpy.typing import ArrayLike

from ...feasibility.constraints import CONSTRAINTS
from ..stagewise import Stage
from .jerk_flow import JerkTrajectory, flow, node_times
from . import smoothed
from .rows import POSITION_ROWS, PathRows
from .solution import Solution
from .solving import Solving
from .starting_points import StartingPoints

#: A start in motion regains the back-offs over 1 / RAMP of the intervals
#: of a segment (:meth:`JerkProgram.free_first_node`).
RAMP = 10

if TYPE_CHECKING:
    from .options import JerkTranscription
    from ...robot.robot import Robot


class JerkProgram(Solving, StartingPoints):
    """The nonlinear program of a :class:`JerkTranscription`.

    See :mod:`planner.optimize.transcription`.

    Built here; solved by :class:`~planner.optimize.transcription.solving.Solving`,
    started by :class:`~planner.optimize.transcription.starting_points.StartingPoints`.

    Attributes
    ----------
    robot : Robot
    transcription : JerkTranscription
    segments : int
        S.
    n : int
        Intervals per segment.
    intervals : int
        K = S n.
    X : casadi.MX, shape (9, K + 1)
        Node states (p, v, a), in m, m/s, m/s^2.
    J : casadi.MX, shape (3, K)
        Interval jerks, m/s^3.
    T : casadi.MX, shape (S, 1)
        Segment durations, s.
    path : PathRows
        The per-point constraint rows.
    """

    def __init__(self, transcription: JerkTranscription, robot: Robot, segments: int):
        import casadi as ca
        if segments < 1:
            raise ValueError("a program needs at least one segment")
        tr = transcription
        self.robot, self.transcription, self.segments = robot, tr, segments
        self.n = n = int(tr.nodes_per_segment)
        self.intervals = K = segments * n
        self.m = m = int(tr.samples_per_interval)
        if n < 1 or m < 1:
            raise ValueError("nodes_per_segment and samples_per_interval must be >= 1")
        self._vars = []            # name, symbol (scaled), shape, scale
        self._lbz, self._ubz, self._z0 = [], [], []
        self._g, self._lbg, self._ubg, self._gblocks = [], [], [], []
        self._objective = ca.MX(0)
        self._nlp, self._gfun, self._solvers = None, None, {}
        self._solves, self._compiled, self.compiled = 0, False, False

        g = robot.gravity
        self._xscale = np.concatenate([np.ones(6), np.full(3, g)])
        self.X = self._variable("X", (9, K + 1), self._xscale[:, None])
        jl = np.inf if tr.jerk_limit is None else float(tr.jerk_limit)
        self.J = self._variable("J", (3, K), 10.0 * g, -jl, jl)
        self.T = self._variable("T", (segments, 1), 1.0, *tr.duration_bounds, init=1.0)
        self._extras = []
        #: The kernel's half-width h, s, of the smoothed-tension rows (None without).
        self.kernel = None
        if tr.smoothed_reach > 0:
            self.kernel = self._variable(smoothed.KERNEL, (1, 1), 1.0, init=0.05)
            self._extras.append(smoothed.KERNEL)

        # One interval as an SX function of its scaled variables, applied at
        # every interval; the last node's rows as another (planner.optimize.stagewise).
        self.path = path = PathRows(robot, tr)
        interval, last = _stage_functions(path, self._xscale, 10.0 * g, n, m)
        self._layout(path, m)
        per = self.check_row.size
        k = np.arange(K)
        i9, i3 = np.arange(9)[:, None], np.arange(3)[:, None]
        at = dict(zip([v[0] for v in self._vars],
                      np.cumsum([0] + [v[2][0] * v[2][1] for v in self._vars])))
        x_at, j_at = at["X"] + 9 * k + i9, at["J"] + 3 * k + i3         # (9, K), (3, K)
        t_at = at["T"] + k // n
        path_rows = 9 * K + per * k + np.arange(per)[:, None]           # (per, K)
        last_rows = 9 * K + per * K + np.arange(path.size)
        self._stages = [
            Stage(interval, np.vstack([x_at, x_at + 9, j_at, t_at[None, :]]),
                  np.vstack([x_at, path_rows])),
            Stage(last, np.concatenate([at["X"] + 9 * K + i9[:, 0], j_at[:, -1]])[:, None],
                  last_rows[:, None])]
        # Placeholders of the path rows for the planner's expressions
        # (tension_margins), replaced by the rows themselves in _ensure_nlp.
        self._path_values = ca.MX.sym("path_values", per, K)
        self._last_values = ca.MX.sym("last_values", path.size, 1)
        self._placeholders = [(self._path_values, path_rows), (self._last_values, last_rows)]
        self._add_g(None, 0.0, 0.0, ("dynamics", 9), size=9 * K)
        self._path_block = self._add_g(None, 0.0, 0.0, ("path", per), size=per * K)
        self._last_block = self._add_g(None, 0.0, 0.0, ("last", path.size), size=path.size)
        self._smoothed_rows(tr, at, 9 * K + per * K + path.size)
        self._set_path_bounds(tr)

    def _smoothed_rows(self, tr, at: dict, first_row: int) -> None:
        """The tension rows of the smoothed motion at every node, when
        ``tr.smoothed_reach`` (:mod:`.smoothed`): their stages, their block
        and the rows that keep every segment longer than the kernel's reach."""
        self.tension_path = None
        if self.kernel is None:
            return
        self.tension_path = PathRows(self.robot, tr.with_options(
            constraints=("tension",), fine_groups=(), samples_per_interval=1))
        r = int(tr.smoothed_reach)
        rows, size = smoothed.stages(self.tension_path, self.n, self.intervals, r,
                                     self.robot.gravity, at, first_row)
        self._stages += rows
        self._smoothed_block = self._add_g(None, 0.0, 0.0,
                                           ("smoothed tension", self.tension_path.size),
                                           size=size)
        self.subject_to(self.T * (r / self.n) - self.kernel, 0.0, np.inf,
                        "segments longer than the smoothed-tension rows' reach")

    def _layout(self, path, m):
        """The rows of one interval's path block (``per`` of them), in order:
        every row of ``path.point`` at each of the m check points, the rows of
        ``path.fine`` half-way between them, the winch-jerk rows at the
        interval's end.  Sets, each shape (per,):

        - ``check_row``: the row of ``path.point`` (R + i for winch-jerk row i);
        - ``check_at``: where in the interval, as a fraction of h;
        - ``check_share``: the fraction of h the point stands for (h / m, or
          h / 2m for a row that is also checked half-way; h at the end).
        """
        size, fine = path.size, path.fine_rows
        ends = size + np.arange(3 if path.jerk is not None else 0)
        share = np.where(np.isin(np.arange(size), fine), 0.5 / m, 1.0 / m)
        self.check_row = np.concatenate([np.tile(np.arange(size), m), np.tile(fine, m), ends])
        self.check_at = np.concatenate([np.repeat(np.arange(m) / m, size),
                                        np.repeat((np.arange(m) + 0.5) / m, fine.size),
                                        np.ones(ends.size)])
        self.check_share = np.concatenate([np.tile(share, m), np.full(m * fine.size, 0.5 / m),
                                           np.ones(ends.size)])

    def _path_block_values(self, point, jerk):
        """A value per row of the path block, shape (per K,): ``point`` (R,)
        at each check point of every interval (:meth:`_layout`), ``jerk`` (3,)
        at its end when the winch-jerk rows are there."""
        values = np.concatenate([point] + ([jerk] if self.path.jerk is not None else []))
        return np.tile(values[self.check_row], self.intervals)

    def _set_path_bounds(self, tr):
        lower, upper, jlo, jhi = self.path.bounds(tr)
        self.set_bounds(self._path_block, self._path_block_values(lower, jlo),
                        self._path_block_values(upper, jhi))
        self.set_bounds(self._last_block, lower, upper)
        if self.tension_path is not None:
            lower, upper = self.tension_path.bounds(tr)[:2]
            nodes = self.intervals + 1
            self.set_bounds(self._smoothed_block, np.tile(lower, nodes), np.tile(upper, nodes))

    def free_first_node(self, free: bool) -> None:
        """Leave the path rows at the first node unbounded and let the
        position rows after it regain their back-offs over the first
        1 / :data:`RAMP` of the intervals of a segment (``free``: a start in
        motion, whose state is given and whose margins are what they are,
        below a back-off too), or bound them as the transcription does.

        The state a start in motion is given lies on a verified motion,
        which may ride a position back-off (plane Pi's, a cable length's,
        kappa's) at its own nodes and dip below it in between: the back-off
        is there for such dips.  A grid that puts a check point in one, with
        no time left to climb back from the given state, makes the program
        infeasible.  Along the ramp those bounds go linearly, check point by
        check point, from the limits themselves to the back-offs'.  The
        tension and winch rows keep theirs whole: the smoothing of the
        played run takes its margin from them (ramped too, 2 of the 29
        appends of ``benchmarks/conveyor.py`` lost their exact pass).
        """
        self._set_path_bounds(self.transcription)
        if not free:
            return
        per = self.check_row.size
        ramp = min(max(1, self.n // RAMP), self.intervals)
        names = {cast(str, CONSTRAINTS[name].backoff) for name in POSITION_ROWS}
        bare = self.transcription.with_options(**{name: 0.0 for name in names})
        lower, upper, jlo, jhi = self.path.bounds(bare)
        lo0, hi0 = (self._path_block_values(b, j)[:per] for b, j in ((lower, jlo), (upper, jhi)))
        lbg, ubg = self._lbg[self._path_block], self._ubg[self._path_block]
        for k in range(ramp):
            w = (k + self.check_at) / ramp                  # along the ramp, 0..1
            rows = slice(k * per, (k + 1) * per)
            for full, zero in ((lbg, lo0), (ubg, hi0)):
                held = full[rows]
                with np.errstate(invalid="ignore"):         # inf - inf where no limit
                    full[rows] = np.where(held == zero, held, zero + w * (held - zero))
        first = np.flatnonzero(self.check_at == 0)       # interval 0's rows at its start
        lbg[first], ubg[first] = -np.inf, np.inf

    def retune(self, transcription: JerkTranscription, robot: Optional[Robot] = None) -> None:
        """Move to the bounds of another transcription of the same structure
        (back-offs, jerk limit, duration bounds); the solver is kept.  With
        ``robot`` (the program's robot with other tension limits, the only
        limits its rows hold through their bounds alone), to that robot's
        tension bounds too.

        Raises
        ------
        ValueError
            When ``transcription.structure()`` differs from the program's.
        """
        if transcription.structure() != self.transcription.structure():
            raise ValueError("retune needs a transcription of the same structure "
                             f"({transcription.structure()} != {self.transcription.structure()})")
        jl = np.inf if transcription.jerk_limit is None else float(transcription.jerk_limit)
        scale = self._vars[1][3].ravel("F")
        self._lbz[1][:], self._ubz[1][:] = -jl / scale, jl / scale
        self._lbz[2][:], self._ubz[2][:] = transcription.duration_bounds
        if robot is not None:
            self.robot = self.path.robot = robot
            if self.tension_path is not None:
                self.tension_path.robot = robot
        self._set_path_bounds(transcription)
        self.transcription = transcription

    # ------------------------------------------------------------ building
    def _variable(self, name, shape, scale, lb=-np.inf, ub=np.inf, init=0.0):
        import casadi as ca
        z = ca.MX.sym(name, shape[0] * shape[1])
        scale = np.broadcast_to(np.asarray(scale, dtype=float), shape).astype(float)

        def flat(value):
            return (np.broadcast_to(np.asarray(value, dtype=float), shape) / scale).ravel("F")

        self._vars.append((name, z, shape, scale))
        self._lbz.append(flat(lb)), self._ubz.append(flat(ub)), self._z0.append(flat(init))
        self._nlp = None                                 # the program changed
        return ca.reshape(z, shape[0], shape[1]) * ca.DM(scale)

    def _add_g(self, expr, lb, ub, block, size=None) -> int:
        """Add a block of rows: an MX expression, or (``expr`` None) ``size``
        stage rows (see :mod:`planner.optimize.stagewise`); returns its handle."""
        import casadi as ca
        if expr is not None:
            expr = ca.vec(expr)
            size = expr.shape[0]
        self._gblocks.append((self.constraint_count(), size, block))
        self._g.append((expr, size))
        self._lbg.append(np.broadcast_to(np.asarray(lb, dtype=float), (size,)).astype(float))
        self._ubg.append(np.broadcast_to(np.asarray(ub, dtype=float), (size,)).astype(float))
        self._nlp = None                                 # the program changed
        return len(self._g) - 1

    def set_bounds(self, handle: int, lb: ArrayLike, ub: ArrayLike) -> None:
        """New bounds for the constraints added under ``handle`` (returned by
        :meth:`subject_to`); the solver is kept."""
        size = self._lbg[handle].size
        self._lbg[handle] = np.broadcast_to(np.asarray(lb, dtype=float), (size,)).astype(float)
        self._ubg[handle] = np.broadcast_to(np.asarray(ub, dtype=float), (size,)).astype(float)

    def add_variable(self, name: str, size: int = 1, lb: float = -np.inf, ub: float = np.inf,
                     init: float = 0.0,
                     scale: float = 1.0) -> Any:
        """Add a planner's decision variable (e.g. a margin, N); returns its MX (size, 1)."""
        var = self._variable(name, (int(size), 1), scale, lb, ub, init)
        self._extras.append(name)
        return var

    def fix_variable(self, name: str, value: ArrayLike) -> None:
        """Fix a variable of :meth:`add_variable` to ``value`` through its
        bounds (a constant the rows read, changed between solves without
        rebuilding the solver: IPOPT takes a fixed variable as a parameter)."""
        k = [v[0] for v in self._vars].index(name)
        _, _, shape, scale = self._vars[k]
        z = (np.broadcast_to(np.asarray(value, dtype=float), shape) / scale).ravel("F")
        self._lbz[k], self._ubz[k], self._z0[k] = z.copy(), z.copy(), z.copy()

    def subject_to(self, expr: Any, lb: float = 0.0, ub: float = 0.0,
                   label: str = "constraint") -> int:
        """Add lb <= expr <= ub elementwise (e.g. periodicity, a margin).

        Returns a handle for :meth:`set_bounds` (new bounds, same solver).
        """
        return self._add_g(expr, lb, ub, ("user", label))

    def minimize(self, expr: Any) -> None:
        """Set the objective: a scalar MX of X, J, T and the added variables."""
        self._objective = expr
        self._nlp = None                                 # the program changed

    # ------------------------------------------------ boundary conditions
    def node(self, segment: int, i: int = 0) -> int:
        """Index of node i of a segment; ``node(s + 1)`` is the end of segment s."""
        return int(segment) * self.n + int(i)

    def _state_index(self, node, which):
        rows = {"p": np.arange(0, 3), "v": np.arange(3, 6), "a": np.arange(6, 9)}[which]
        return node * 9 + rows, rows

    def fix(self, node: int, which: str, value: ArrayLike) -> None:
        """Fix p, v or a (``which``) at a node to ``value`` (m, m/s, m/s^2).

        Done through the variable bounds, which are inputs of the solver:
        fixing other values between solves (another target, a continuation)
        does not rebuild it.
        """
        idx, rows = self._state_index(node, which)
        z = np.broadcast_to(np.asarray(value, dtype=float), (3,)) / self._xscale[rows]
        self._lbz[0][idx] = z
        self._ubz[0][idx] = z

    def free(self, node: int, which: str) -> None:
        """Undo :meth:`fix`."""
        idx, _ = self._state_index(node, which)
        self._lbz[0][idx] = -np.inf
        self._ubz[0][idx] = np.inf

    def variable_bounds(self) -> dict:
        """Current bounds of every variable, unscaled: name -> (lower, upper),
        each of the variable's shape (fixed states have lower == upper)."""
        out = {}
        for (name, _, shape, scale), lo, hi in zip(self._vars, self._lbz, self._ubz):
            out[name] = (lo.reshape(shape, order="F") * scale, hi.reshape(shape, order="F") * scale)
        return out

    def bound_durations(self, lower: ArrayLike, upper: ArrayLike) -> None:
        """Bounds on the segment durations, s (scalars or shape (S,); equal
        bounds fix them)."""
        self._lbz[2][:] = np.broadcast_to(lower, (self.segments,))
        self._ubz[2][:] = np.broadcast_to(upper, (self.segments,))

    # ------------------------------------------------ objective helpers
    def total_time(self) -> Any:
        """Sum of the segment durations, s (MX)."""
        import casadi as ca
        return ca.sum1(self.T)

    def jerk_energy(self) -> Any:
        """Integral of |j|^2 over the motion, m^2/s^5 (exact: j is piecewise constant)."""
        import casadi as ca
        hrow = ca.kron(self.T.T, ca.DM.ones(1, self.n)) / self.n
        return ca.sum2(hrow * ca.sum1(self.J ** 2))

    def tension_margins(self) -> Any:
        """The tension margins at every check point, N (MX column).

        tau_i - tau_min and tau_max - tau_i of every cable at every check
        point (the winch-jerk end points excepted); a common lower bound on
        them is the max-margin objective.
        """
        import casadi as ca
        path = self.path
        t_lo, t_hi = CONSTRAINTS["tension"].limit(self.robot)
        if not path.tension_rows:
            raise ValueError("the program has no tension rows")
        out, kinds = [], {row: (low, high) for row, low, high in path.tension_rows}
        checks = [(self._path_values[q, :], self.check_row[q])
                  for q in range(self.check_row.size) if self.check_row[q] in kinds]
        for values, row in checks + [(self._last_values[row, :], row) for row in kinds]:
            low, high = kinds[row]
            if low is not None:
                out.append(ca.vec(values * low - t_lo))
            if high is not None:
                out.append(ca.vec(t_hi - values * high))
        return ca.vertcat(*out)

    # ------------------------------------------------ the decision vector
    def _split(self, vector) -> dict:
        """A vector over the decision variables split by variable, each part flat
        as stored (scaled, column-major)."""
        out, off = {}, 0
        for name, _, shape, _ in self._vars:
            size = shape[0] * shape[1]
            out[name] = np.asarray(vector[off:off + size], dtype=float)
            off += size
        return out

    def constraint_count(self) -> int:
        """Number of constraint rows (the length of a solution's ``lam_g``)."""
        return int(sum(size for _, size in self._g))

    def variable_count(self) -> int:
        """Number of decision variables (the length of a solution's ``lam_x``)."""
        return int(sum(shape[0] * shape[1] for _, _, shape, _ in self._vars))

    def unpack(self, z: np.ndarray) -> dict:
        """Unscaled values of every variable of a scaled vector, by name, in its shape."""
        parts = self._split(z)
        return {name: parts[name].reshape(shape, order="F") * scale
                for name, _, shape, scale in self._vars}

    def trajectory(self, solution: Solution) -> "JerkTrajectory":
        """The exact piecewise-cubic motion of a solution."""
        return JerkTrajectory(node_times(solution.durations, self.n), solution.x,
                              solution.jerk)


def _stage_functions(path, xscale, js, n: int, m: int):
    """(interval, last): one interval as a CasADi SX function of its scaled
    variables (state, next state, jerk, segment duration -> the flow's
    defect and the path rows at its m check points, half-way between them
    and the winch-jerk rows), and the last node's path rows (state, jerk);
    states scaled by ``xscale`` (9,), jerks by ``js``, n intervals a segment."""
    import casadi as ca
    zx, zx1, zj, zt = ca.SX.sym("x", 9), ca.SX.sym("x1", 9), ca.SX.sym("j", 3), ca.SX.sym("T")
    xs = ca.DM(xscale)
    xk, xk1, jk, hk = zx * xs, zx1 * xs, zj * js, zt / n
    p1, v1, a1 = flow(xk, jk, hk)
    defect = (ca.vertcat(p1, v1, a1) - xk1) / xs
    rows = []
    for q in range(m):
        pq, vq, aq = flow(xk, jk, hk * (q / m)) if q else (xk[0:3], xk[3:6], xk[6:9])
        rows.append(path.point(pq, vq, aq, jk))
    if path.fine is not None:
        for q in range(m):
            rows.append(path.fine(*flow(xk, jk, hk * ((q + 0.5) / m)), jk))
    if path.jerk is not None:
        rows.append(path.jerk(xk1[0:3], xk1[3:6], xk1[6:9], jk))   # = the flow at a solution
    interval = ca.Function("interval", [ca.vertcat(zx, zx1, zj, zt)],
                           [ca.vertcat(defect, *rows)])
    last = ca.Function("last", [ca.vertcat(zx, zj)],
                       [path.point(xk[0:3], xk[3:6], xk[6:9], jk)])
    return interval, last
