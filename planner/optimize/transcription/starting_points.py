"""Starting points of a jerk program: an initial vector from states or from a
trajectory, and a solution carried to another grid with its multipliers."""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import ArrayLike

from .jerk_flow import node_times
from .solution import Multipliers, ProgramLayout, Solution

if TYPE_CHECKING:
    from .program import JerkProgram
    from ...feasibility.trajectory import Trajectory


class StartingPoints(ProgramLayout):
    """The starting points of :class:`~planner.optimize.transcription.program.JerkProgram`
    (a base class of it)."""

    def initial(self, x: Optional[ArrayLike] = None, jerk: Optional[ArrayLike] = None,
                durations: Optional[ArrayLike] = None, **extras) -> np.ndarray:
        """A scaled initial vector.

        Parameters
        ----------
        x : array_like, shape (K + 1, 9), optional
            Node states.
        jerk : array_like, shape (K, 3), optional
        durations : array_like, shape (S,), optional
        **extras
            Values of added variables, by name.
        """
        values = {"X": None if x is None else np.asarray(x, float).T,
                  "J": None if jerk is None else np.asarray(jerk, float).T,
                  "T": None if durations is None else np.asarray(durations, float).reshape(-1, 1)}
        values.update({k: np.asarray(v, float).reshape(-1, 1) for k, v in extras.items()})
        out = []
        for (name, _, shape, scale), z0 in zip(self._vars, self._z0):
            value = values.get(name)
            out.append(z0 if value is None
                       else (np.broadcast_to(value, shape) / scale).ravel("F"))
        return np.concatenate(out)

    def guess_from(self, trajectory: Trajectory, durations: ArrayLike, **extras) -> np.ndarray:
        """A scaled initial vector sampled from a trajectory.

        Parameters
        ----------
        trajectory : Trajectory
            Evaluated at the node times; the jerks are the differences of its
            accelerations, so the guess's a and j agree.
        durations : array_like, shape (S,)
            Segment durations, s (summing to the trajectory's duration).
        **extras
            Values of added variables, by name.
        """
        t = node_times(durations, self.n)
        s = trajectory.evaluate(t)
        jerk = np.diff(s.a, axis=0) / np.diff(t)[:, None]
        return self.initial(np.hstack([s.p, s.v, s.a]), jerk, durations, **extras)

    def resample(self, program: "JerkProgram", solution: Solution) -> tuple:
        """A solution of ``program`` (the same segments, another grid) as a warm
        start of this program: (scaled z0, :class:`Multipliers` or None).

        The primal point samples the solution's motion (:meth:`guess_from`).
        The multipliers, when the two programs have the same path rows, are
        carried in time (:meth:`carried`).
        """
        if program.segments != self.segments:
            raise ValueError(f"resample needs a program of {self.segments} segments, "
                             f"not {program.segments}")
        z0 = self.guess_from(program.trajectory(solution), solution.durations, **solution.extras)
        if program.path.labels != self.path.labels:
            return z0, None
        return z0, self.carried(program, solution, node_times(solution.durations, program.n),
                                node_times(solution.durations, self.n), program.n / self.n)

    def carried(self, program: "JerkProgram", multipliers: Multipliers | Solution,
                t_from: np.ndarray, t_to: np.ndarray, ratio=None) -> Multipliers:
        """The multipliers of a solve of ``program`` (the same path rows, node
        times ``t_from``, s, shape (K' + 1,)) carried onto this program's
        nodes at the times ``t_to`` (s, shape (K + 1,), on the same clock;
        a later stretch of it, for the rest of a motion).

        Interpolated in time: the dynamics' (discrete costates) as they are,
        a path row's as a density over the share of its interval its check
        point stands for (:meth:`_carried_path_rows`), the jerk bounds'
        weighing h; ``ratio`` is this program's interval over ``program``'s
        there (default measured interval by interval).  The durations and
        added variables keep theirs; the planner's constraint blocks of the
        same label and size keep theirs, the others start at zero.
        """
        lam_g_from, lam_x_from = multipliers.lam_g, multipliers.lam_x
        assert lam_g_from is not None and lam_x_from is not None  # a solve's solution has them
        t_from, t_to = np.asarray(t_from, dtype=float), np.asarray(t_to, dtype=float)
        starts = t_to[:-1]
        if ratio is None:
            k = np.clip(np.searchsorted(t_from, starts, side="right") - 1, 0, len(t_from) - 2)
            ratio = np.diff(t_to) / np.diff(t_from)[k]
        ratio = np.broadcast_to(np.asarray(ratio, dtype=float), starts.shape)
        theirs = {_block_key(block): lam_g_from[off:off + size]
                  for off, size, block in program._gblocks}
        lam_g = []
        for _, size, block in self._gblocks:
            value = theirs.get(_block_key(block), np.zeros(0))
            if block[0] == "dynamics":
                lam_g.append(_interp(value, 9, starts, t_from))
            elif block[0] == "path":
                lam_g.append(self._carried_path_rows(program, value, t_from, t_to, ratio))
            elif value.size == size:                     # the last node, a planner's block
                lam_g.append(value * (ratio[-1] if block[0] == "last" else 1.0))
            else:
                lam_g.append(np.zeros(size))
        theirs_x, lam_x = program._split(lam_x_from), []
        for name, _, shape, _ in self._vars:             # multipliers of the scaled bounds
            if name == "J":                              # column-major (3, K): by interval
                lam_x.append((_interp(theirs_x["J"], 3, starts, t_from).reshape(-1, 3)
                              * ratio[:, None]).ravel())
            elif name != "X" and theirs_x.get(name, np.zeros(0)).size == shape[0] * shape[1]:
                lam_x.append(theirs_x[name])
            else:
                lam_x.append(np.zeros(shape[0] * shape[1]))
        return Multipliers(np.concatenate(lam_g), np.concatenate(lam_x))

    def same_layout(self, program: "JerkProgram") -> bool:
        """True when ``program`` has this one's variables and constraint
        blocks (names, shapes, labels and sizes): a solution of one is a
        starting point of the other as it is, else :meth:`resample` it."""
        return ([(name, shape) for name, _, shape, _ in self._vars]
                == [(name, shape) for name, _, shape, _ in program._vars]
                and [(size, _block_key(b)) for _, size, b in self._gblocks]
                == [(size, _block_key(b)) for _, size, b in program._gblocks])

    def _carried_path_rows(self, program, value, t_from, t_to, ratio) -> np.ndarray:
        """The path block's multipliers ``value`` of ``program`` (node times
        ``t_from``) carried onto this one's check points (node times ``t_to``;
        the layout of :meth:`JerkProgram._layout`), shape (per K,).

        A row's multiplier at a check point weighs the share of its interval
        that the point stands for (h / m, or h / 2m for a row of
        ``fine_groups``; h for a winch-jerk row at the interval's end), so it
        is carried as a density: divided by that share, interpolated, row by
        row, at this program's check points, multiplied by this program's
        share and by ``ratio`` (shape (K,): this program's interval over
        ``program``'s there).
        """
        v = np.asarray(value, dtype=float).reshape(program.intervals, -1)
        out = np.empty((self.intervals, self.check_row.size))
        for row in np.unique(self.check_row):
            mine, theirs = self.check_row == row, program.check_row == row
            since = (t_from[:-1, None] + np.diff(t_from)[:, None]
                     * program.check_at[theirs]).ravel()
            at = (t_to[:-1, None] + np.diff(t_to)[:, None] * self.check_at[mine]).ravel()
            order = np.argsort(since, kind="stable")
            density = (v[:, theirs] / program.check_share[theirs]).ravel()[order]
            out[:, mine] = np.interp(at, since[order], density).reshape(self.intervals, -1) \
                * (self.check_share[mine] * ratio[:, None])
        return out.ravel()


def _interp(values, width, at, t_from) -> np.ndarray:
    """Values (width per interval of a program with node times ``t_from``) at
    the interval starts ``at``, flat."""
    v = np.asarray(values, dtype=float).reshape(-1, width)
    return np.stack([np.interp(at, t_from[:-1], v[:, i]) for i in range(width)],
                    axis=1).ravel()


def _block_key(block):
    """Blocks of the transcription by kind, a planner's by kind and label."""
    return block if block[0] == "user" else block[0]
