"""The winch lag (planner.simulate.lag) against an independent filter, the
exact solution of its ODE, and itself split into windows."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.signal import lfilter

from planner.simulate.lag import BLOCK, Lag, recurrence


def lfilter_lag(dt, lag, cmd):
    """The same lag as SciPy's direct-form filter, in one pass."""
    a = math.exp(-dt / lag)
    c = lag / dt * (1 - a)
    y = lfilter([1 - c, c - a], [1.0, -a], cmd - cmd[0], axis=0) + cmd[0]
    return y, (cmd - y) / lag


def command(n, k=3, seed=0):
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(scale=1e-3, size=(n, k)), axis=0) + rng.uniform(0.5, 2.0, k)


@pytest.mark.parametrize("lag", [1e-5, 2e-4, 5e-3, 0.05, 10.0])
def test_the_lag_is_scipys_filter(lag):
    dt, cmd = 1.0 / 3000, command(5000)
    y, dy = Lag(dt, lag)(cmd)
    ref, dref = lfilter_lag(dt, lag, cmd)
    assert np.allclose(y, ref, rtol=0, atol=1e-13)
    assert np.allclose(dy, dref, rtol=1e-9, atol=1e-9)


def test_a_ramp_lags_by_its_time_constant_as_the_ode_says():
    """T y' = u - y with u = r t from rest at u(0): y = r (t - T (1 - e^(-t/T)))."""
    dt, lag, rate = 1e-3, 0.02, 0.3
    t = np.arange(4000) * dt
    y, dy = Lag(dt, lag)(np.column_stack([rate * t, -rate * t]))
    exact = rate * (t - lag * (1 - np.exp(-t / lag)))
    assert np.allclose(y[:, 0], exact, rtol=0, atol=1e-14)
    assert np.allclose(y[:, 1], -exact, rtol=0, atol=1e-14)
    assert np.allclose(dy[:, 0], rate * (1 - np.exp(-t / lag)), rtol=0, atol=1e-10)


@settings(max_examples=40, deadline=None)
@given(blocks=st.lists(st.integers(0, 4), min_size=1, max_size=6),
       tail=st.integers(1, 2 * BLOCK), lag=st.sampled_from([1e-4, 5e-3, 0.1]))
def test_windows_that_end_on_blocks_give_the_doubles_of_one_pass(blocks, tail, lag):
    """The simulation's windows: the first sample and whole blocks, then
    whole blocks (none too: an empty window), then any rest."""
    cuts = [1 + BLOCK * blocks[0]] + [BLOCK * b for b in blocks[1:]]
    dt, cmd = 1.0 / 3000, command(sum(cuts) + tail, seed=len(cuts))
    whole = Lag(dt, lag)(cmd)
    split, start = Lag(dt, lag), 0
    parts = []
    for n in cuts + [len(cmd) - sum(cuts)]:
        parts.append(split(cmd[start:start + n]))
        start += n
    for got, want in zip((np.concatenate([p[i] for p in parts]) for i in (0, 1)), whole):
        assert np.array_equal(got, want)


def test_the_scan_is_the_recursion():
    rng = np.random.default_rng(3)
    e = rng.normal(size=(1000, 2))
    for a in (0.0, 0.3, 0.999, 1.0):
        want, prev = np.empty_like(e), np.zeros(2)
        for n in range(len(e)):
            prev = a * prev + e[n]
            want[n] = prev
        assert np.allclose(recurrence(e, a), want, rtol=1e-12, atol=1e-12)
