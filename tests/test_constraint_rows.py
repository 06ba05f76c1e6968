"""Each constraint is defined once, in its catalogue record: the verifier's
margins, the transcription's CasADi rows and the TOPP-RA path rows all
follow from its bounds.  These tests run over the whole catalogue, so a new
constraint is covered by its record alone: its program rows must keep the
verifier's margin less the back-off, at states the planners never saw.
"""

import dataclasses

import numpy as np
import pytest

from planner import load_problem
from planner.feasibility.constraints import CATALOGUE, CONSTRAINTS
from planner.feasibility.verify import margins
from planner.motions.path import path_rows
from planner.optimize.transcription import GROUPS, JerkTranscription, PathRows

#: Back-offs unlike the defaults, each of a different size.
BACKOFFS = dict(tension_backoff=0.3, length_backoff=0.02, kappa_backoff=0.01,
                winch_backoff=0.1)


@pytest.fixture(scope="module")
def general():
    """The general layout of problems/ (six tension rows, every limit but
    the winch jerk), given a jerk limit too."""
    robot = load_problem("problems/p2p_general.yaml").robot
    robot.winch = dataclasses.replace(robot.winch, max_jerk=3e6)
    return robot


def states(robot, n=40, seed=3):
    """Random positions about the start of p2p_general, with velocities,
    accelerations and jerks a swing reaches."""
    rng = np.random.default_rng(seed)
    p = np.array([0.0, 0.0, -1.0]) + rng.uniform(-0.4, 0.4, (n, 3))
    v = rng.uniform(-2.0, 2.0, (n, 3))
    a = rng.uniform(-8.0, 8.0, (n, 3))
    j = rng.uniform(-200.0, 200.0, (n, 3))
    return np.arange(n, dtype=float), p, v, a, j


def backoff(robot, spec, tr) -> float:
    """The back-off of ``spec`` in its unit."""
    b = getattr(tr, spec.backoff)
    return b * spec.limit(robot) if spec.relative_backoff else b


@pytest.mark.parametrize("spec", [c for c in CATALOGUE if c.backoff is not None],
                         ids=lambda c: c.name)
def test_program_rows_keep_the_verifiers_margin_less_the_backoff(general, spec):
    assert spec.applies(general)
    tr = JerkTranscription(constraints=GROUPS, **BACKOFFS)
    rows = PathRows(general, tr)
    t, p, v, a, j = states(general)
    want = margins(general, t, p, a, v=v, jerk=j, commanded=False)[spec.name]
    which = [i for i, (group, _) in enumerate(rows.labels) if group == spec.name]
    assert len(which) == want.shape[1]
    for k in range(len(t)):
        value = np.asarray(rows.point(p[k], v[k], a[k], j[k])).ravel()[which]
        lo, hi = rows.lower[which], rows.upper[which]
        if spec.name == "constraint_singularity":      # the row is kappa squared
            got = np.sqrt(value) - np.sqrt(lo)
        else:
            got = np.minimum(value - lo, hi - value) * rows.scale[which]
        np.testing.assert_allclose(got, want[k] - backoff(general, spec, tr),
                                   rtol=1e-9, atol=1e-9 * max(1.0, spec.scale(general)))


@pytest.mark.parametrize("name", ["tension", "winch_acceleration"])
def test_path_rows_keep_the_verifiers_margin_less_their_margin(general, name):
    """TOPP-RA's rows along a straight path at (u, x) = (s'', s'^2)."""
    spec, backoff = CONSTRAINTS[name], 0.2
    n = 30
    s = np.linspace(0.0, 1.0, n)
    d1 = np.tile([0.3, -0.2, 0.1], (n, 1))
    p = np.array([0.0, 0.0, -1.0]) + s[:, None] * d1
    d2 = np.zeros((n, 3))
    rng = np.random.default_rng(5)
    u, x = rng.uniform(-3.0, 3.0, n), rng.uniform(0.0, 4.0, n)
    rows = path_rows(general, p, d1, d2, backoff)
    pdd, v = d1 * u[:, None] + d2 * x[:, None], d1 * np.sqrt(x)[:, None]
    want = margins(general, s, p, pdd, v=v, commanded=False)[name]
    which = [i for i, unit in enumerate(rows.units) if unit == spec.unit]
    value = rows.values(u, x)[:, which]
    got = np.minimum(value - rows.lo[which], rows.hi[which] - value)
    size = backoff * general.mass * general.gravity / 3 if name == "tension" \
        else backoff * spec.limit(general)
    np.testing.assert_allclose(got, want - size, rtol=1e-9, atol=1e-6)


def test_a_margin_is_the_distance_to_the_nearer_bound(general):
    value = np.linspace(-1e3, 1e3, 101)
    for spec in CATALOGUE:
        if not spec.applies(general):
            continue
        lo, hi = spec.bounds(general)
        m = spec.margin(general, value)
        inside = (value >= (-np.inf if lo is None else lo)) \
            & (value <= (np.inf if hi is None else hi))
        assert np.array_equal(m >= 0, inside), spec.name
        for side in (lo, hi):
            if side is not None:
                assert np.all(m <= np.abs(value - side) + 1e-12), spec.name
        b_lo, b_hi = spec.bounds(general, 0.1)
        shift = 0.1 * spec.limit(general) if spec.relative_backoff else 0.1
        assert b_lo == pytest.approx(lo + shift), spec.name
        assert (b_hi is None) == (hi is None), spec.name


def test_the_catalogues_table_shows_each_records_formula():
    import planner.feasibility.constraints as module
    rows = {line.split()[0].strip("`"): " ".join(line.split()[2:])
            for line in module.__doc__.splitlines() if line.startswith("``")}
    for spec in CATALOGUE:
        assert spec.formula in rows[spec.name], (spec.name, rows[spec.name])
