"""Cable-length rates at the winches: the CasADi expressions against numpy."""

import numpy as np
import pytest

from planner.robot.winch import cable_rates, symbolic_rates

from conftest import general_robot


@pytest.mark.parametrize("layout", ["special", "general"])
def test_symbolic_winch_rates_agree_with_numpy(layout, sec7):
    import casadi as ca
    robot = sec7 if layout == "special" else general_robot(3)
    rng = np.random.default_rng(11)
    n = 200
    p = robot.plane_point + rng.uniform(-1, 1, (n, 3)) - [0, 0, 1.5]
    v, a, j = (rng.normal(0, s, (n, 3)) for s in (1.0, 5.0, 50.0))
    syms = [ca.SX.sym(c, 3) for c in "pvaj"]
    e = symbolic_rates(robot, *syms)
    f = ca.Function("rates", syms, [e["rho"], e["rho_d"], e["rho_dd"], e["rho_ddd"]])
    got = [np.array(x).T for x in f.map(n)(p.T, v.T, a.T, j.T)]
    want = cable_rates(robot, p, v, a, j)
    for g, w in zip(got, want):
        assert np.allclose(g, w, rtol=1e-12, atol=1e-12)
    assert set(symbolic_rates(robot, syms[0], syms[1])) == {"rho", "rho_d"}
