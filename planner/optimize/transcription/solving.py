"""Solving a jerk program: its NLP and IPOPT solvers, built on first use,
the solve, and what a solution violates, where and when."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any, Optional

import numpy as np
from numpy.typing import ArrayLike

from .. import compiled
from ..stagewise import Stagewise
from .jerk_flow import node_times
from .solution import ProgramLayout, Solution

if TYPE_CHECKING:
    from ..stagewise import Stage
    from .solution import Multipliers

#: Default IPOPT options of :meth:`JerkProgram.solve` (overridable per call).
IPOPT_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.max_iter": 800,
    "ipopt.tol": 1e-8,
    "ipopt.constr_viol_tol": 1e-8,
    "ipopt.acceptable_constr_viol_tol": 1e-4,     # a winch row: 1e-4 of its limit
    "ipopt.mu_strategy": "adaptive",
    # MUMPS on IPOPT's KKT matrices of these programs (rows and variables
    # scaled to order one): without MC64 permutation and scaling, in AMD
    # order, a factorisation costs 10-20 % less (IPOPT's own default with
    # MA27 scales nothing either).
    "ipopt.mumps_permuting_scaling": 0,
    "ipopt.mumps_scaling": 0,
    "ipopt.mumps_pivot_order": 0,
    # No residual check (and refinement) of each KKT solve: 10-15 % less
    # per iteration, the same iterations on every point-to-point benchmark
    # case; the verifier checks every result independently anyway.
    "ipopt.fast_step_computation": "yes",
}

#: IPOPT options for a re-solve that starts from a previous solution (its
#: multipliers too when the constraints are the same).
WARM_OPTIONS = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.mu_init": 1e-4,
    "ipopt.warm_start_bound_push": 1e-8,
    "ipopt.warm_start_mult_bound_push": 1e-8,
    "ipopt.bound_push": 1e-8,
    "ipopt.bound_frac": 1e-8,
}



class Solving(ProgramLayout):
    """The solving part of :class:`~planner.optimize.transcription.program.JerkProgram`
    (a base class of it; the program's variables, rows and blocks are
    built there).

    Inside :func:`planner.optimize.compiled.compiling`, a program's
    :data:`~planner.optimize.compiled.COMPILE_AFTER`-th solve (its first in
    a block that compiles at once) builds its NLP again with compiled stage
    derivatives (the same values, fewer seconds); ``compiled`` tells whether
    the current NLP has them.
    """

    # Set by JerkProgram.__init__ (declared here for the type checker only;
    # the layout both parts read is ProgramLayout's).
    compiled: bool
    _lbz: list[np.ndarray]
    _ubz: list[np.ndarray]
    _g: list[tuple[Any, int]]                   # MX rows or None (stage rows), size
    _lbg: list[np.ndarray]
    _ubg: list[np.ndarray]
    _extras: list[str]
    _stages: list[Stage]
    _objective: Any
    _placeholders: list
    _nlp: Optional[dict]
    _derivatives: dict
    _gfun: Any
    _solvers: dict
    _solves: int
    _compiled: bool
    _path_block: int
    _last_block: int

    if TYPE_CHECKING:
        def unpack(self, z: np.ndarray) -> dict: ...

        def constraint_count(self) -> int: ...

        def _path_block_values(self, point: np.ndarray,
                               jerk: Optional[np.ndarray]) -> np.ndarray: ...

    def _build(self, options=None):
        """The IPOPT solver for these options: built on first use, kept (one
        per set of options) until the program changes."""
        import casadi as ca
        merged = dict(IPOPT_OPTIONS)
        merged.update(options or {})
        key = tuple(sorted((k, repr(v)) for k, v in merged.items()))
        self._ensure_nlp()
        if key not in self._solvers:
            self._solvers[key] = ca.nlpsol("jerk_program", "ipopt", self._nlp,
                                           dict(merged, **self._derivatives))
        return self._solvers[key]

    def _ensure_nlp(self):
        """The NLP, its derivative functions and the constraint function, after any change."""
        import casadi as ca
        if self._nlp is None:
            self._solvers = {}
            z = ca.vertcat(*[v[1] for v in self._vars])
            user = [e for e, _ in self._g if e is not None]
            core = Stagewise(z, self._stages, compiled=self._compiled and compiled.wanted())
            self.compiled = core.compiled
            self._nlp, self._derivatives = core.nlp(
                self._objective, ca.vertcat(*user) if user else ca.MX(0, 1), self._placeholders)
            self._gfun = ca.Function("g", [z], [self._nlp["g"]])

    def solve(self, z0: np.ndarray, warm: Optional[Solution | Multipliers] = None,
              options: Optional[dict] = None) -> Solution:
        """Run IPOPT from a scaled initial vector (:meth:`initial`, :meth:`guess_from`).

        Parameters
        ----------
        z0 : ndarray
        warm : Solution or Multipliers, optional
            Multipliers that start this solve, e.g. a previous solution's
            (use with ``{"ipopt.warm_start_init_point": "yes"}``).
        options : dict, optional
            IPOPT options replacing :data:`IPOPT_OPTIONS` (each set of options
            has its own solver, built once and kept until the program changes).

        Returns
        -------
        Solution
        """
        self._solves += 1
        if not self._compiled and self._solves >= compiled.compile_after() and \
                compiled.wanted():
            self._compiled, self._nlp = True, None            # the next build compiles
        solver = self._build(options)
        args: dict[str, Any] = dict(x0=z0, lbx=np.concatenate(self._lbz),
                                    ubx=np.concatenate(self._ubz),
                                    lbg=np.concatenate(self._lbg), ubg=np.concatenate(self._ubg))
        if warm is not None and warm.lam_g is not None and len(warm.lam_g) == len(args["lbg"]):
            args.update(lam_g0=warm.lam_g, lam_x0=warm.lam_x)
        start = time.perf_counter()
        res = solver(**args)
        elapsed = time.perf_counter() - start
        stats = solver.stats()
        z = np.array(res["x"]).ravel()
        vals = self.unpack(z)
        seen = self._excess(np.array(res["g"]).ravel())  # the rows as IPOPT sees them
        worst = int(np.argmax(seen)) if seen.size else -1
        status = stats.get("return_status", "unknown")
        return Solution(
            success=bool(stats.get("success", False))
            or status in ("Solve_Succeeded", "Solved_To_Acceptable_Level"),
            status=status, x=vals["X"].T, jerk=vals["J"].T, durations=vals["T"].ravel(),
            extras={k: vals[k].ravel() for k in self._extras}, objective=float(res["f"]),
            iterations=int(stats.get("iter_count", -1)), solve_time=elapsed,
            max_violation=float(seen[worst] * self._row_units()[worst]) if seen.size else 0.0,
            worst=self.describe_row(worst, vals["T"].ravel())
            if seen.size and seen[worst] > 0 else "",
            z=z, lam_x=np.array(res["lam_x"]).ravel(), lam_g=np.array(res["lam_g"]).ravel())

    def violations(self, z: np.ndarray) -> np.ndarray:
        """How far each constraint row is violated at a scaled vector (0 where
        it holds), in the row's units (a winch row's in rad/s, rad/s^2 or
        rad/s^3 at the motor, not as a fraction of its limit)."""
        self._ensure_nlp()
        return self._excess(np.array(self._gfun(z)).ravel()) * self._row_units()

    def _excess(self, g) -> np.ndarray:
        """How far constraint values ``g`` (rows as IPOPT sees them, winch rows
        over their limits) lie outside their bounds."""
        lbg, ubg = np.concatenate(self._lbg), np.concatenate(self._ubg)
        return np.maximum(0.0, np.maximum(lbg - g, g - ubg))

    def _row_units(self) -> np.ndarray:
        """What each constraint row was divided by (:attr:`PathRows.scale`), shape (rows,)."""
        path = self.path
        units = np.ones(self.constraint_count())
        for handle, rows in ((self._path_block,
                              self._path_block_values(path.scale, path.jerk_scale)),
                             (self._last_block, path.scale)):
            offset, size, _ = self._gblocks[handle]
            units[offset:offset + size] = rows
        return units

    def describe_row(self, i: int, durations: ArrayLike) -> str:
        """Which constraint row ``i`` is: its group, where and when."""
        for offset, size, block in self._gblocks:
            if offset <= i < offset + size:
                r = i - offset
                kind = block[0]
                t = node_times(durations, self.n)
                if kind == "dynamics":
                    k = r // 9
                    return f"dynamics defect at node {k + 1}, t = {t[k + 1]:.4f} s"
                if kind == "path":
                    k, q = divmod(r, block[1])
                    row, frac = int(self.check_row[q]), float(self.check_at[q])
                    group, where = (self.path.labels + self.path.jerk_labels)[row]
                    return f"{group} at {where}, t = {t[k] + frac * (t[k + 1] - t[k]):.4f} s"
                if kind == "last":
                    group, where = self.path.labels[r]
                    return f"{group} at {where}, t = {t[-1]:.4f} s"
                return block[1]
        return "unknown"

    # ------------------------------------------------------------ results
