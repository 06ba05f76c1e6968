"""The stage-wise derivatives (planner.optimize.stagewise) against CasADi's own
derivatives of the same expressions and against finite differences."""

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from planner import Robot
from planner.motions.point_to_point import PointToPointProblem, swing_guess
from planner.optimize.stagewise import Stage, Stagewise

from conftest import general_robot

TEMPLATES = Path(__file__).resolve().parent.parent / "planner" / "templates"
START = [0.0, 0.0, -1.2]
NONE = ca.DM(0, 1)


def program(robot, kind, target, **options):
    problem = PointToPointProblem(robot, START, [target], mirror=False)    # two legs
    tr = problem.transcription.with_options(nodes_per_segment=5, **options)
    prog = problem.program(tr)
    problem.set_objective(prog, kind, 2.5)
    guess, legs = swing_guess(robot, problem.stops, 1)
    extras = {"margin": 0.3} if kind == "max-margin" else {}
    return prog, prog.guess_from(guess, legs, **extras)


def reference(prog, z0, sigma, lam):
    """CasADi's derivatives of the program with the placeholders substituted."""
    nlp = prog._nlp
    z = nlp["x"]
    out = ca.Function("ref", [z], [nlp["g"], ca.jacobian(nlp["g"], z), ca.gradient(nlp["f"], z),
                                   ca.triu(ca.hessian(sigma * nlp["f"]
                                                      + ca.dot(ca.DM(lam), nlp["g"]), z)[0])])
    return [np.array(ca.densify(v)) for v in out(z0)]


CASES = [("sec7", "min-time", {}), ("sec7", "max-margin", {}), ("sec7", "min-jerk", {}),
         ("sec7", "min-time", {"samples_per_interval": 2}), ("general", "max-margin", {})]


@pytest.mark.parametrize("layout, kind, options", CASES)
def test_derivatives_match_casadi_and_finite_differences(layout, kind, options):
    if layout == "sec7":
        robot, target = Robot.from_yaml(TEMPLATES / "robot_sec7.yaml"), [0.7, 0.0, -1.2]
    else:
        robot = general_robot()
        target = [0.1, 0.05, -1.0]
    prog, z0 = program(robot, kind, target, **options)
    prog._ensure_nlp()
    d = prog._derivatives
    rng = np.random.default_rng(1)
    z0 = z0 + 0.01 * rng.standard_normal(z0.size)
    m = prog._nlp["g"].shape[0]
    lam, sigma = rng.standard_normal(m), 0.7
    g_ref, jac_ref, grad_ref, hess_ref = reference(prog, z0, sigma, lam)

    g, jac = (np.array(ca.densify(v)) for v in d["jac_g"](z0, NONE))
    f, grad = (np.array(ca.densify(v)) for v in d["grad_f"](z0, NONE))
    hess = np.array(ca.densify(d["hess_lag"](z0, NONE, sigma, lam)))
    assert np.allclose(g, g_ref, rtol=0, atol=1e-12)
    assert np.abs(jac - jac_ref).max() <= 1e-10 * max(1.0, np.abs(jac_ref).max())
    assert np.abs(grad - grad_ref).max() <= 1e-12
    assert np.abs(hess - hess_ref).max() <= 1e-10 * max(1.0, np.abs(hess_ref).max())
    assert np.all(np.tril(hess, -1) == 0)                       # upper triangle only

    # independent: central differences of g and of the Lagrangian's gradient
    eps = 1e-6
    for _ in range(3):
        u = rng.standard_normal(z0.size)
        gp = np.array(prog._gfun(z0 + eps * u)).ravel()
        gm = np.array(prog._gfun(z0 - eps * u)).ravel()
        fd = (gp - gm) / (2 * eps)
        assert np.abs(jac @ u - fd).max() <= 1e-5 * max(1.0, np.abs(fd).max())

        def lagrangian_gradient(z):
            _, gr = d["grad_f"](z, NONE)
            _, jg = d["jac_g"](z, NONE)
            return sigma * np.array(gr).ravel() + np.array(ca.densify(jg)).T @ lam

        fd2 = (lagrangian_gradient(z0 + eps * u) - lagrangian_gradient(z0 - eps * u)) / (2 * eps)
        full = hess + np.triu(hess, 1).T
        assert np.abs(full @ u - fd2).max() <= 1e-4 * max(1.0, np.abs(fd2).max())


def test_shared_variables_are_summed():
    """Two stages sharing a variable: the Hessian entry is the sum of theirs."""
    w = ca.SX.sym("w", 2)
    f = ca.Function("f", [w], [w[0] ** 2 * w[1]])
    z = ca.MX.sym("z", 3)
    sw = Stagewise(z, [Stage(f, np.array([[0, 2], [1, 1]]), np.array([[0, 1]]))])
    # rows: z0^2 z1 and z2^2 z1
    nlp, d = sw.nlp(ca.MX(0), ca.MX(0, 1), [])
    z0, weights = np.array([1.5, -0.5, 2.0]), np.array([0.3, -1.2])
    hess = np.array(ca.densify(d["hess_lag"](z0, NONE, 1.0, weights)))
    expected = np.array([[2 * weights[0] * z0[1], 2 * weights[0] * z0[0], 0.0],
                         [0.0, 0.0, 2 * weights[1] * z0[2]],
                         [0.0, 0.0, 2 * weights[1] * z0[1]]])
    assert np.allclose(hess, expected, rtol=0, atol=1e-14)
    g, jac = d["jac_g"](z0, NONE)
    assert np.allclose(np.array(g).ravel(), [z0[0] ** 2 * z0[1], z0[2] ** 2 * z0[1]])


def test_expressions_must_be_affine_in_the_stage_values():
    w = ca.SX.sym("w", 1)
    f = ca.Function("f", [w], [ca.sin(w)])
    z = ca.MX.sym("z", 2)
    sw = Stagewise(z, [Stage(f, np.array([[0, 1]]), np.array([[0, 1]]))])
    c = ca.MX.sym("c", 2)
    nlp, _ = sw.nlp(ca.sum1(c) + z[0] ** 2, c[0] - 2 * c[1], [(c, np.array([0, 1]))])
    value = ca.Function("g", [z], [nlp["g"], nlp["f"]])([0.3, 0.4])
    assert np.allclose(np.array(value[0]).ravel(), [np.sin(0.3), np.sin(0.4),
                                                    np.sin(0.3) - 2 * np.sin(0.4)])
    with pytest.raises(ValueError, match="affine"):
        sw.nlp(c[0] * c[1], ca.MX(0, 1), [(c, np.array([0, 1]))])
    with pytest.raises(ValueError, match="affine"):
        sw.nlp(ca.MX(0), z[0] * c[0], [(c, np.array([0, 1]))])


def test_rows_must_cover_the_stage_rows_once():
    w = ca.SX.sym("w", 1)
    f = ca.Function("f", [w], [w])
    z = ca.MX.sym("z", 2)
    with pytest.raises(ValueError, match="each once"):
        Stagewise(z, [Stage(f, np.array([[0, 1]]), np.array([[0, 0]]))])
