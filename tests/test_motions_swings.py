"""The point-to-point planner's initial guesses: pendulum half-swings through
their turning points, and a motion stretched in time."""

import numpy as np

from planner.motions.swings import SwingGuess, half_swing_time, stretched, swing_guess

from conftest import START


def test_half_swings_rest_at_their_turning_points_and_are_continuous():
    turns = [[0.0, 0.0, -1.2], [0.3, 0.0, -1.2], [-0.1, 0.2, -1.1]]
    guess = SwingGuess(turns, [0.8, 1.1])
    s = guess.evaluate([0.0, 0.8, 1.9])
    assert np.allclose(s.p, turns) and np.abs(s.v).max() < 1e-12
    d = 1e-7                                                 # v continuous at the hinge
    v = guess.evaluate([0.8 - d, 0.8 + d]).v
    assert np.abs(v[1] - v[0]).max() < 1e-5
    mid = guess.evaluate([0.4]).p[0]                         # the midpoint at half time
    assert np.allclose(mid, 0.5 * (np.array(turns[0]) + turns[1]))


def test_half_swing_time_is_half_the_linear_pendulum_period(sec7):
    a, b = np.array(START), np.array([0.6, 0.0, -1.2])
    depth = sec7.height_below_plane(0.5 * (a + b))[0]
    assert np.isclose(half_swing_time(sec7, a, b), np.pi / np.sqrt(sec7.gravity / depth))


def test_a_back_swing_turns_at_minus_half_the_leg_first(sec7):
    stops = np.array([START, [0.6, 0.0, -1.2], START])
    guess, legs = swing_guess(sec7, stops, 2)
    a, b = stops[0], stops[1]
    assert np.allclose(guess.turns, [a, a - 0.5 * (b - a), b, a])  # the way back: one swing
    assert len(legs) == 2 and np.isclose(legs.sum(), guess.duration)
    assert np.isclose(legs[1], half_swing_time(sec7, b, a))


def test_a_half_swing_to_a_target_backs_up_too(sec7):
    """With ``rest_end`` False the last stop is a target: its leg makes the
    back-swing as well (the half swing of a mirrored plan)."""
    stops = np.array([START, [0.6, 0.0, -1.2]])
    guess, legs = swing_guess(sec7, stops, 2, rest_end=False)
    a, b = stops
    assert np.allclose(guess.turns, [a, a - 0.5 * (b - a), b]) and len(legs) == 1
    rest, _ = swing_guess(sec7, stops, 2)
    assert np.allclose(rest.turns, [a, b])                   # a last leg to rest: one swing


def test_stretched_is_the_same_path_slower(sec7):
    guess, _ = swing_guess(sec7, np.array([START, [0.5, 0.0, -1.2], START]), 1)
    slow = stretched(guess, 1.5)
    t = np.linspace(0.0, guess.duration, 7)
    s, f = guess.evaluate(t), slow.evaluate(1.5 * t)
    assert np.isclose(slow.duration, 1.5 * guess.duration)
    assert np.allclose(f.p, s.p) and np.allclose(f.v, s.v / 1.5)
    assert np.allclose(f.a, s.a / 1.5 ** 2) and np.allclose(f.j, s.j / 1.5 ** 3)
