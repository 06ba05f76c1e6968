"""A point-to-point min-time program re-stated stage by stage, for fatrop and
for sqpmethod with a structure-exploiting QP solver (benchmarks/solvers.py).

:class:`planner.optimize.transcription.JerkProgram` orders its decision
vector by variable (all node states, then all jerks, then the durations)
and couples every interval to its segment's duration.  fatrop's structure
detection (``structure_detection: auto``) needs an optimal-control layout
instead: z = [s_0, u_0, s_1, u_1, ..., s_K], with gap rows
s_{k+1} - F(s_k, u_k) whose Jacobian in s_{k+1} is exactly the identity,
and every other row a function of one stage's (s_k, u_k) only.  Here:

- the state s_k = (x_k scaled as in the program (9), the S segment durations,
  the jerk of the previous interval (3, scaled)); the durations and the
  previous jerk are carried by gaps T_{k+1} = T_k, jp_{k+1} = u_k;
- the control u_k = the scaled jerk of interval k;
- the rows of stage k: the program's path rows of interval k (its stage
  function with x_{k+1} replaced by the flow, which it equals at a
  solution), an equality row per fixed state entry (the program fixes them
  through the variable bounds), the balanced-jerk row jp_k + u_k = 0 at
  each leg joint; the last stage has the program's last-node rows;
- the objective sum T + w sum_k (T_s / n) |j_k|^2, as
  :func:`planner.motions.point_to_point.program.set_objective` (min-time).

The same optimum as the program's, in another layout: :meth:`to_program`
and :meth:`from_program` carry vectors between the two.
"""

from __future__ import annotations

import numpy as np

BALANCE = "balanced jerk at the stops"


class StageMajor:
    """The stage-major form of a min-time point-to-point ``prog``.

    Attributes
    ----------
    nlp : dict
        ``{"x", "f", "g"}`` (SX) for :func:`casadi.nlpsol`.
    lbx, ubx, lbg, ubg : ndarray
        Its bounds, read from the program at construction (:meth:`refresh`
        reads them again after the program's stops moved).
    equality : list of bool
        Which rows are equalities (fatrop's ``equality`` option).
    """

    def __init__(self, prog, jerk_weight: float):
        import casadi as ca
        self.prog, self.weight = prog, float(jerk_weight)
        self.K, self.S, self.n = prog.intervals, prog.segments, prog.n
        for _, _, block in prog._gblocks:
            if block[0] == "user" and block[1] != BALANCE:
                raise ValueError(f"stage-major form: unsupported rows {block[1]!r}")
        if prog._extras:
            raise ValueError("stage-major form: no extra variables (min-time only)")
        self.ns = 9 + self.S + 3
        self.joints = {prog.node(i) for i in range(1, self.S)}
        self._sym = [ca.SX.sym(f"s{k}", self.ns) for k in range(self.K + 1)]
        self._u = [ca.SX.sym(f"u{k}", 3) for k in range(self.K)]
        parts = []
        for k in range(self.K):
            parts += [self._sym[k], self._u[k]]
        parts.append(self._sym[self.K])
        self._offsets = np.cumsum([0] + [p.shape[0] for p in parts])
        self._build_rows()
        self.refresh()

    # ------------------------------------------------------------ building
    def _stage_path(self):
        """SX function (x (9), T (1), u (3)) -> the program's path rows of one
        interval, x_{k+1} replaced by the flow from (x, u, T)."""
        import casadi as ca
        from planner.optimize.transcription.jerk_flow import flow
        interval = self.prog._stages[0].function
        xs, js = ca.DM(self.prog._xscale), 10.0 * self.prog.robot.gravity
        x, t, u = ca.SX.sym("x", 9), ca.SX.sym("T"), ca.SX.sym("u", 3)
        nxt = ca.vertcat(*flow(x * xs, u * js, t / self.n)) / xs
        rows = interval(ca.vertcat(x, nxt, u, t))
        return ca.Function("path", [x, t, u], [nxt, rows[9:]])

    def _build_rows(self):
        """The rows in stage order and the objective (SX); records where each
        row of the program's path and last blocks went."""
        import casadi as ca
        path = self._stage_path()
        last = self.prog._stages[1].function
        rows, self._kinds = [], []                 # kind: ("gap"|"path"|"fix"|"bal"|"last", k)
        f = 0
        seg = np.arange(self.K) // self.n
        lbz = self.prog._lbz[0].reshape(self.K + 1, 9)
        ubz = self.prog._ubz[0].reshape(self.K + 1, 9)
        self._fixed = [np.flatnonzero(lbz[k] == ubz[k]) for k in range(self.K + 1)]
        for k in range(self.K):
            s, u = self._sym[k], self._u[k]
            x, T, jp = s[:9], s[9:9 + self.S], s[9 + self.S:]
            nxt, prow = path(x, T[int(seg[k])], u)
            rows.append(self._sym[k + 1] - ca.vertcat(nxt, T, u))
            self._kinds.append(("gap", k, self.ns))
            rows.append(prow)
            self._kinds.append(("path", k, prow.shape[0]))
            self._add_stage_rows(rows, k, x, jp, u)
            js = 10.0 * self.prog.robot.gravity
            f += self.weight * T[int(seg[k])] / self.n * ca.sumsqr(u * js)
        s = self._sym[self.K]
        x, jp = s[:9], s[9 + self.S:]
        lrow = last(ca.vertcat(x, jp))
        rows.append(lrow)
        self._kinds.append(("last", self.K, lrow.shape[0]))
        self._add_stage_rows(rows, self.K, x, jp, None)
        f += ca.sum1(self._sym[0][9:9 + self.S])
        self.nlp = {"x": ca.vertcat(*[p for pair in zip(self._sym, self._u) for p in pair],
                                    self._sym[self.K]),
                    "f": f, "g": ca.vertcat(*rows)}

    def _add_stage_rows(self, rows, k, x, jp, u):
        """Stage k's equality rows: fixed states, the first stage's previous
        jerk (zero: it has none), the balanced jerk at a joint."""
        if self._fixed[k].size:
            rows.append(x[self._fixed[k].tolist()])
            self._kinds.append(("fix", k, self._fixed[k].size))
        if k == 0:
            rows.append(jp)
            self._kinds.append(("jp0", k, 3))
        if u is not None and k in self.joints:
            rows.append(jp + u)
            self._kinds.append(("bal", k, 3))

    def refresh(self) -> None:
        """Read the program's bounds again (the stops fixed anew, the same
        states fixed)."""
        prog = self.prog
        lbz0 = prog._lbz[0].reshape(self.K + 1, 9)
        ubz0 = prog._ubz[0].reshape(self.K + 1, 9)
        lbg_p, ubg_p = np.concatenate(prog._lbg), np.concatenate(prog._ubg)
        path_off = prog._gblocks[prog._path_block][0]
        per = prog._gblocks[prog._path_block][2][1]
        last_off = prog._gblocks[prog._last_block][0]
        lbg, ubg = [], []
        for kind, k, size in self._kinds:
            if kind in ("gap", "jp0", "bal"):
                lo = hi = np.zeros(size)
            elif kind == "path":
                sl = slice(path_off + per * k, path_off + per * (k + 1))
                lo, hi = lbg_p[sl], ubg_p[sl]
            elif kind == "last":
                lo, hi = lbg_p[last_off:last_off + size], ubg_p[last_off:last_off + size]
            else:
                if not np.array_equal(np.flatnonzero(lbz0[k] == ubz0[k]), self._fixed[k]):
                    raise ValueError("stage-major form: other states fixed; build it anew")
                lo = hi = lbz0[k][self._fixed[k]]
            lbg.append(lo)
            ubg.append(hi)
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self.equality = [bool(e) for e in self.lbg == self.ubg]
        jl, ju = prog._lbz[1][:3], prog._ubz[1][:3]
        tl, tu = prog._lbz[2], prog._ubz[2]
        inf = np.full(self.ns, np.inf)
        s_lo, s_hi = -inf.copy(), inf.copy()
        s_lo[9:9 + self.S], s_hi[9:9 + self.S] = tl, tu
        lbx, ubx = [], []
        for _k in range(self.K):
            lbx += [s_lo, jl]
            ubx += [s_hi, ju]
        lbx.append(s_lo)
        ubx.append(s_hi)
        self.lbx, self.ubx = np.concatenate(lbx), np.concatenate(ubx)

    # ------------------------------------------------------------ vectors
    def from_program(self, z) -> np.ndarray:
        """A program's scaled vector in this layout."""
        parts = self.prog._split(np.asarray(z, float))
        X = parts["X"].reshape(self.K + 1, 9)
        J = parts["J"].reshape(self.K, 3)
        T = parts["T"]
        out = []
        for k in range(self.K + 1):
            jp = J[k - 1] if k else np.zeros(3)
            out.append(np.concatenate([X[k], T, jp]))
            if k < self.K:
                out.append(J[k])
        return np.concatenate(out)

    def to_program(self, w) -> np.ndarray:
        """A vector of this layout as the program's scaled vector."""
        w = np.asarray(w, float)
        X, J = [], []
        for k in range(self.K + 1):
            o = self._offsets[2 * k]
            X.append(w[o:o + 9])
            if k < self.K:
                J.append(w[o + self.ns:o + self.ns + 3])
        T = w[9:9 + self.S]
        return np.concatenate([np.concatenate(X), np.concatenate(J), T])

    def multipliers_from_program(self, lam_g, lam_x) -> tuple:
        """(lam_g, lam_x) of this layout from a program's: the path and last
        rows as they are, the gaps the negated dynamics rows (the gap is
        -defect), a fixed state's its bound's; the carried durations and
        previous jerks zero."""
        prog = self.prog
        lam_g = np.asarray(lam_g, float)
        lx = prog._split(np.asarray(lam_x, float))
        lamX = lx["X"].reshape(self.K + 1, 9)
        path_off = prog._gblocks[prog._path_block][0]
        per = prog._gblocks[prog._path_block][2][1]
        last_off = prog._gblocks[prog._last_block][0]
        out = []
        for kind, k, size in self._kinds:
            if kind == "gap":
                v = np.zeros(size)
                v[:9] = -lam_g[9 * k:9 * k + 9]
            elif kind == "path":
                v = lam_g[path_off + per * k:path_off + per * (k + 1)]
            elif kind == "last":
                v = lam_g[last_off:last_off + size]
            elif kind == "fix":
                v = lamX[k][self._fixed[k]]
            else:
                v = np.zeros(size)
            out.append(v)
        J = lx["J"].reshape(self.K, 3)
        T = lx["T"]
        lx_out = []
        for k in range(self.K + 1):
            lx_out.append(np.concatenate([np.zeros(9), T if k == 0 else np.zeros(self.S),
                                          np.zeros(3)]))
            if k < self.K:
                lx_out.append(J[k])
        return np.concatenate(out), np.concatenate(lx_out)
