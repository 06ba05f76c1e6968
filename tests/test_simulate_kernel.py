"""The compiled step map of planner.simulate (CasADi SX, :func:`_kernel_steps`)
against the numpy reference integrator (:func:`_reference_steps`, selected
by the private switch ``planner.simulate.kernel._REFERENCE``): the same run to
rounding, positions within 1e-9 m and tensions within 1e-6 N, at every
recorded row and at every integration step.

Whole file: ~15 s on a 2-core x86_64 machine (the numpy reference runs
~5000 steps of a 2.4 s point-to-point motion, once for one case and once
for three).
"""

import shutil

import numpy as np
import pytest

import planner
import planner.simulate.kernel as simulate_module
from planner.optimize import compiled
from planner.export.export import read_csv
from planner.simulate import Case, simulate, simulate_cases
from planner.simulate.kernel import integrate
from planner.simulate.model import Model

#: Largest position difference kernel - reference, m.
POSITION_TOL = 1e-9
#: Largest tension difference kernel - reference, N.
TENSION_TOL = 1e-6


@pytest.fixture(scope="module")
def p2p(quick_files):
    """problems/p2p_single_sec7.yaml planned (once for the run: conftest), exported at
    1 kHz and read back."""
    problem = planner.load_problem("problems/p2p_single_sec7.yaml")
    assert problem.output.rate == 1000.0
    return problem.robot, read_csv(quick_files)


def both(func, monkeypatch):
    """func() with the compiled kernel, then with the numpy reference."""
    kernel = func()
    with monkeypatch.context() as m:
        m.setattr(simulate_module, "_REFERENCE", True)
        reference = func()
    return kernel, reference


def assert_same_result(a, b):
    np.testing.assert_allclose(a.p, b.p, rtol=0, atol=POSITION_TOL)
    np.testing.assert_allclose(a.tensions, b.tensions, rtol=0, atol=TENSION_TOL)
    np.testing.assert_allclose(a.quaternion, b.quaternion, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.angular_velocity, b.angular_velocity, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.energy, b.energy, rtol=1e-12, atol=1e-9)
    assert [(e.cable, e.start, e.end) for e in a.slack] == \
        [(e.cable, e.start, e.end) for e in b.slack]
    assert a.settings == b.settings
    assert a.ok == b.ok


def test_one_case_matches_the_reference(p2p, monkeypatch):
    robot, rows = p2p
    kernel, reference = both(lambda: simulate(robot, rows), monkeypatch)
    # Substeps, several renormalisation stretches and a tail shorter than a block.
    n_sub, steps = kernel.settings["substeps"], kernel.settings["steps"]
    assert n_sub > 1
    assert steps > 2 * simulate_module.RENORM_ROWS * n_sub and steps % simulate_module.BLOCK
    assert_same_result(kernel, reference)
    # (The messages may name different cables where two tie for the smallest
    # tension, as on this symmetric motion: rounding picks one.)


def test_a_batch_of_three_cases_matches_the_reference(p2p, monkeypatch):
    robot, rows = p2p
    cases = [Case.of(robot, com_offset=(0.01, -0.004, 0.006)),
             Case.of(robot, length_error=(0.002, -0.002, 0.0, 0.0, 0.001, 0.0)),
             Case.of(robot, lag=0.02, damping=0.05)]
    kernel, reference = both(lambda: simulate_cases(robot, rows, cases), monkeypatch)
    for a, b in zip(kernel, reference):
        assert_same_result(a, b)
    # The cases differ from each other by far more than the tolerances.
    assert np.abs(kernel[0].p - kernel[1].p).max() > 1e-5
    assert np.abs(kernel[1].tensions - kernel[2].tensions).max() > 1e-2


def loose_start(robot, cases, slack=0.01):
    """A model of ``cases`` hanging at (0, 0, -1.2) on cables ``slack`` m
    shorter than their lengths, so the platform bounces and the cables
    lose and regain tension; the lengths swing by +-slack."""
    model = Model(robot, cases)
    model.beta[:] = 1e-4
    x0 = np.array([[0.0, 0.0, -1.2]] * len(cases)) + model.delta
    length = np.linalg.norm(robot.frame - robot.platform - [0.0, 0.0, -1.2], axis=1)
    return model, x0, length - slack


def test_every_step_matches_with_slack_and_substeps(monkeypatch):
    """integrate itself on two cases: per-step tensions (slack included)
    and the recorded rows at 3 steps a row, over a run whose steps are not a
    multiple of the block."""
    robot = planner.load_problem("problems/circle_sec7.yaml").robot
    cases = [Case.of(robot), Case.of(robot, com_offset=(0.0, 0.01, 0.0),
                                     inertia=np.diag([0.02, 0.03, 0.05]))]
    model, x0, l0 = loose_start(robot, cases)
    n_sub, rows = 3, 700
    n = n_sub * rows
    dt = 2e-4
    t = np.arange(n + 1) * dt
    omega = 2 * np.pi * 3.0                             # the winches swing at 3 Hz
    l0_all = l0 + 0.004 * np.sin(omega * t)[:, None, None] * np.ones((1, 2, 6))
    l0_dot_all = 0.004 * omega * np.cos(omega * t)[:, None, None] * np.ones((1, 2, 6))
    q0 = np.tile([1.0, 0.0, 0.0, 0.0], (2, 1))
    nu0 = np.array([[0.0, 0.3, -0.5, 2.0, -1.0, 0.5], [0.1, 0.0, 0.4, 0.0, 1.5, -2.0]])
    run = lambda: integrate(model, x0, q0, nu0, l0_all, l0_dot_all, dt, n_sub)  # noqa: E731
    (x, q, nu, tension), (x_ref, q_ref, nu_ref, tension_ref) = both(run, monkeypatch)
    assert x.shape == (rows + 1, 2, 3) and tension.shape == (n + 1, 2, 6)
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=POSITION_TOL)
    np.testing.assert_allclose(q, q_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(nu, nu_ref, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tension, tension_ref, rtol=0, atol=TENSION_TOL)
    slack = tension == 0
    assert np.array_equal(slack, tension_ref == 0)
    assert slack.any() and (~slack).any()               # cables went slack and taut again
    # |q| = 1 to rounding: renormalised every RENORM_ROWS rows.
    assert np.abs(np.linalg.norm(q, axis=-1) - 1).max() < 1e-13


def test_divergence_is_caught_at_the_same_renormalisation(monkeypatch):
    """A step far beyond the stability limit: the state overflows and both
    integrators refuse it at the first renormalisation after that."""
    robot = planner.load_problem("problems/circle_sec7.yaml").robot
    model, x0, l0 = loose_start(robot, [Case.of(robot)], slack=1e-3)
    n = 3 * simulate_module.RENORM_ROWS
    dt = 0.01                                           # omega_max dt ~ 7
    l0_all = np.broadcast_to(l0, (n + 1, 1, 6)).copy()
    q0, nu0 = np.array([[1.0, 0.0, 0.0, 0.0]]), np.zeros((1, 6))
    messages = []

    def run():
        with np.errstate(all="ignore"), pytest.raises(FloatingPointError) as err:
            integrate(model, x0, q0, nu0, l0_all, np.zeros_like(l0_all), dt, 1)
        messages.append(str(err.value))

    both(run, monkeypatch)
    assert messages[0] == messages[1]
    assert "diverged before t = 2.5600 s" in messages[0]


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_the_block_compiled_to_c_runs_the_same_doubles(p2p, monkeypatch, tmp_path):
    """Wherever compiling is possible (not only inside
    planner.optimize.compiled.compiling) the blocks run compiled: the whole
    run (three cases, slack included) is bit for bit the virtual machine's
    (PLANNER_COMPILE=0)."""
    monkeypatch.setenv(compiled.CACHE, str(tmp_path))
    monkeypatch.setattr(compiled, "_failed", None)
    robot, rows = p2p
    cases = [Case.of(robot), Case.of(robot, com_offset=(0.01, -0.004, 0.006)),
             Case.of(robot, lag=0.02, damping=0.05)]
    monkeypatch.setenv(compiled.SWITCH, "0")
    plain = simulate_cases(robot, rows, cases)
    monkeypatch.delenv(compiled.SWITCH)
    simulate_module._compiled_block.cache_clear()
    assert not compiled.wanted() and compiled.available()
    fast = simulate_cases(robot, rows, cases)
    assert simulate_module._compiled_block(simulate_module.BLOCK).class_name() == "External"
    simulate_module._compiled_block.cache_clear()
    for a, b in zip(plain, fast):
        for name in ("p", "tensions", "quaternion", "angular_velocity", "energy"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        assert a.ok == b.ok and a.message == b.message
