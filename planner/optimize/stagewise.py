"""Exact derivatives of a stage-wise nonlinear program, for CasADi's ``nlpsol``.

A transcribed motion is a program whose nonlinear part is one small function
applied at every stage (an interval of the grid): the interval's dynamics
defects and path constraints are an SX function of ~20 decision variables,
mapped over K intervals.  CasADi can differentiate the mapped MX graph as a
whole, but then each IPOPT iteration pays MX overhead, or, with ``expand``,
the build pays for symbolic derivatives of the K-fold expanded graph (the
figures: docs/point-to-point.md, "Speed").

Here the derivatives are taken once, of the small function: its Jacobian and
the upper triangle of its weighted Hessian are SX functions mapped over the
stages, and their values are scattered into the program's sparse Jacobian
and Hessian by constant sparse matrices (entries of stages that share a
variable, e.g. the node between two intervals or a segment duration, are
summed there).

The rest of the program -- the planner's objective and extra constraints --
are ordinary MX expressions of the decision vector z and of placeholders C
that stand for the stage outputs (the ``placeholders`` of
:meth:`Stagewise.nlp`).  They may be nonlinear in z but must be affine in C
(a margin below a tension, a periodicity, a total time are), so that their
second derivatives through C reduce to the stage Hessians with combined
multipliers:

    nabla^2 L = sigma f_zz + lam_u . u_zz + sum_stages nabla^2 (weights . c),
    weights = lam_c + (df/dC)^T sigma + (du/dC)^T lam_u.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass
class Stage:
    """One stage function applied over several stages.

    Parameters
    ----------
    function : casadi.Function
        SX function of one column vector w (n_w,) to one column vector y (n_y,).
    inputs : ndarray of int, shape (n_w, S)
        Index into the decision vector z of each input of each stage.
    rows : ndarray of int, shape (n_y, S)
        Constraint row of each output of each stage.
    """

    function: Any                           # a casadi.Function
    inputs: np.ndarray
    rows: np.ndarray


class Stagewise:
    """The constraint rows of a set of stage functions, with exact derivatives.

    Parameters
    ----------
    z : casadi.MX
        The decision vector (a vertcat of MX symbols), shape (n, 1).
    stages : list of Stage
        Their rows together must be 0 .. m_c - 1, each once.
    compiled : bool
        Compile the stage Jacobians and Hessians to C
        (:func:`planner.optimize.compiled.compile_functions`; the same values, 3-5x
        faster), else (or when that fails) evaluate them on CasADi's
        virtual machine.

    Attributes
    ----------
    size : int
        m_c, the number of stage rows.
    values : casadi.MX
        The stage rows as a function of z, shape (m_c, 1), in row order.
    compiled : bool
        Whether the derivatives were compiled.
    """

    def __init__(self, z: Any, stages: list[Stage], compiled: bool = False):
        import casadi as ca
        self.z, self.stages = z, list(stages)
        n = z.shape[0]
        rows = np.concatenate([s.rows.ravel("F") for s in self.stages])
        self.size = m = rows.size
        if not np.array_equal(np.sort(rows), np.arange(m)):
            raise ValueError("the stage rows must be 0 .. m - 1, each once")
        outputs, jac_r, jac_c = [], [], []
        hess_r, hess_c = [], []
        self._jac, self._hess = [], []
        # each stage's inputs gathered from z once, (n_w, S), for g and its derivatives
        self._inputs = [ca.reshape(z[s.inputs.ravel("F").tolist()], *s.inputs.shape)
                        for s in self.stages]
        for s, inputs in zip(self.stages, self._inputs):
            f, count = s.function, s.inputs.shape[1]
            w = ca.SX.sym("w", f.size1_in(0))
            y = f(w)
            outputs.append(ca.vec(f.map(count)(inputs)))
            jac = ca.jacobian(y, w)
            jr, jc = jac.sparsity().get_triplet()
            self._jac.append(ca.Function("stage_jac", [w], [_nonzeros(jac)]))
            jac_r.append(s.rows[np.asarray(jr, int), :].ravel("F"))
            jac_c.append(s.inputs[np.asarray(jc, int), :].ravel("F"))
            weights = ca.SX.sym("weights", y.shape[0])
            hess = ca.triu(ca.hessian(ca.dot(weights, y), w)[0])
            hr, hc = hess.sparsity().get_triplet()
            self._hess.append(ca.Function("stage_hess", [w, weights], [_nonzeros(hess)]))
            a = s.inputs[np.asarray(hr, int), :].ravel("F")
            b = s.inputs[np.asarray(hc, int), :].ravel("F")
            hess_r.append(np.minimum(a, b))
            hess_c.append(np.maximum(a, b))
        self.compiled = compiled and self._compile()
        order = np.argsort(rows)
        self.values = ca.vertcat(*outputs)[order.tolist()]
        self.jacobian_sparsity, self._jac_scatter = _scatter(
            np.concatenate(jac_r), np.concatenate(jac_c), (m, n))
        self.hessian_sparsity, self._hess_scatter = _scatter(
            np.concatenate(hess_r), np.concatenate(hess_c), (n, n))

    def _compile(self) -> bool:
        """Replace the stage derivatives by their compiled counterparts;
        False when they cannot be compiled (they stay as they are)."""
        from .compiled import compile_functions
        names = [f"{kind}{i}" for kind in ("jac", "hess") for i in range(len(self.stages))]
        done = compile_functions(dict(zip(names, self._jac + self._hess)))
        if done is None:
            return False
        count = len(self.stages)
        self._jac = [done[n] for n in names[:count]]
        self._hess = [done[n] for n in names[count:]]
        return True

    def jacobian(self) -> Any:
        """d values / dz, MX of shape (m_c, n) with :attr:`jacobian_sparsity`."""
        import casadi as ca
        vals = [ca.vec(fj.map(s.inputs.shape[1])(inputs))
                for s, fj, inputs in zip(self.stages, self._jac, self._inputs)]
        return ca.MX(self.jacobian_sparsity, ca.mtimes(self._jac_scatter, ca.vertcat(*vals)))

    def hessian(self, weights: Any) -> Any:
        """Upper triangle of sum_i w_i nabla^2 values_i, MX (n, n).

        Parameters
        ----------
        weights : casadi.MX, shape (m_c, 1)
            A weight per stage row (in row order).
        """
        import casadi as ca
        vals = []
        for s, fh, inputs in zip(self.stages, self._hess, self._inputs):
            stage = ca.reshape(weights[s.rows.ravel("F").tolist()], s.rows.shape[0],
                               s.rows.shape[1])
            vals.append(ca.vec(fh.map(s.inputs.shape[1])(inputs, stage)))
        return ca.MX(self.hessian_sparsity, ca.mtimes(self._hess_scatter, ca.vertcat(*vals)))

    def nlp(self, f: Any, g: Any, placeholders: list) -> tuple:
        """The program min f s.t. bounds on (stage rows, g), with exact derivatives.

        Parameters
        ----------
        f : casadi.MX, scalar
            Objective, of z and the placeholders.
        g : casadi.MX, shape (m_u, 1)
            The other constraint rows (they follow the stage rows), of z and
            the placeholders.
        placeholders : list of (casadi.MX, ndarray of int)
            MX symbols, each with the stage row that each of its entries
            (column-major) stands for.  ``f`` and ``g`` must be affine in them.

        Returns
        -------
        nlp : dict
            ``{"x", "f", "g"}`` for :func:`casadi.nlpsol`, the placeholders
            replaced by the stage rows.
        options : dict
            ``grad_f``, ``jac_g`` and ``hess_lag`` for nlpsol's options.

        Raises
        ------
        ValueError
            When f or g is not affine in the placeholders.
        """
        import casadi as ca
        z, m = self.z, self.size
        syms = [p for p, _ in placeholders]
        rows = [np.asarray(r, int).ravel("F") for _, r in placeholders]
        C = ca.vertcat(*[ca.vec(p) for p in syms]) if syms else ca.MX(0, 1)
        crow = np.concatenate(rows) if syms else np.zeros(0, int)
        A, fC = _slopes(f, g, C)                         # DM (m_u, nC), (1, nC)

        jc = self.jacobian()
        jc_c = jc[crow.tolist(), :]
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", m + g.shape[0])
        place = ca.DM.triplet(crow.tolist(), list(range(crow.size)), ca.DM.ones(crow.size),
                              m, crow.size)
        weights = lam_g[:m] + ca.mtimes(place, ca.mtimes(A.T, lam_g[m:]) + lam_f * fC.T)
        hess = self.hessian(weights) + ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g[m:], g), z)[0])
        f_z, g_z, grad, jac, hess = _bind(
            [f, g, ca.gradient(f, z) + ca.mtimes(jc_c.T, fC.T),
             ca.vertcat(jc, ca.jacobian(g, z) + ca.mtimes(A, jc_c)), hess], syms, rows, self.values)
        g_all = ca.vertcat(self.values, g_z)
        p = ca.MX.sym("p", 0, 1)
        options = {
            "grad_f": ca.Function("nlp_grad_f", [z, p], [f_z, grad]),
            "jac_g": ca.Function("nlp_jac_g", [z, p], [g_all, jac]),
            "hess_lag": ca.Function("nlp_hess_l", [z, p, lam_f, lam_g], [hess]),
        }
        return {"x": z, "f": f_z, "g": g_all}, options


def _slopes(f, g, C):
    """(dg/dC, df/dC), constant DM matrices (m_u, nC) and (1, nC); ValueError
    when f or g is not affine in the placeholders C."""
    import casadi as ca
    try:
        slopes = ca.Function("slopes", [], [ca.jacobian(g, C), ca.jacobian(f, C)])()
    except RuntimeError as err:
        raise ValueError("the objective and the extra constraints must be affine in "
                         "the stage values") from err
    return slopes["o0"], slopes["o1"]


def _bind(exprs: list, syms, rows, values) -> list:
    """``exprs`` with each placeholder of ``syms`` replaced by its stage rows
    ``rows`` of ``values``."""
    import casadi as ca
    return ca.graph_substitute(exprs, syms, [
        ca.reshape(values[r.tolist()], *p.shape) for p, r in zip(syms, rows)]) \
        if syms else exprs


def _nonzeros(expr):
    """The structural nonzeros of an SX matrix as a column (CasADi's order)."""
    import casadi as ca
    return ca.vertcat(*expr.nonzeros()) if expr.nnz() else ca.SX(0, 1)


def _scatter(rows, cols, shape):
    """Sparsity of the entries (rows, cols) of a matrix of ``shape`` (duplicates
    summed) and the 0/1 DM that maps the entries' values to its nonzeros (in
    CasADi's column-major order)."""
    import casadi as ca
    rows, cols = np.asarray(rows, int), np.asarray(cols, int)
    key = cols * shape[0] + rows                     # column-major position
    unique, where = np.unique(key, return_inverse=True)
    sparsity = ca.Sparsity.triplet(shape[0], shape[1], (unique % shape[0]).tolist(),
                                   (unique // shape[0]).tolist())
    scatter = ca.DM.triplet(where.tolist(), list(range(key.size)), ca.DM.ones(key.size),
                            unique.size, key.size)
    return sparsity, scatter
