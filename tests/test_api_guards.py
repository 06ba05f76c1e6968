"""The library's guards (issue 13, "Library API"): ``verify``, ``export_csv``,
``solve`` and ``Trajectory.sample`` refuse arguments of the wrong shape or
type with a clear error naming the argument (InputError, a ValueError, for
bad values; TypeError for a wrong kind of object), never an AttributeError
from deep inside; ``export_csv`` verifies at 2 kHz or finer whatever its
rate; the verification of a plan is bounded before it allocates.

Issue "hostile inputs, round 3": every function and class that takes arrays
or numbers refuses complex, object and text arrays with a TypeError naming
itself and the argument (:func:`planner.errors.real_array`), where numpy
would cast complex numbers to their real part with only a warning; lists
of floats, integers and booleans keep working."""

import dataclasses
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from planner import (InfeasibleError, InputError, Limits, Robot, Sampled, Trajectory, Winch,
                     export_csv, load_problem, solve, triangle_hexagon_layout, verify)
from planner.export.export import forward_kinematics
from planner.files import bounds
from planner.robot import kinetostatics, workspace
from planner.errors import real_array, real_number
from planner.motions import transitions
from planner.feasibility.result import check
from planner.files.bounds import VERIFY_RATE
from planner.files.bounds import MAX_SAMPLES

ROOT = Path(__file__).resolve().parent.parent
P2P = ROOT / "problems" / "p2p_single_sec7.yaml"
CIRCLE = ROOT / "problems" / "circle_sec7.yaml"
N = 50


@pytest.fixture(scope="module")
def robot():
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    return Robot(frame, platform, 2.0, limits=Limits(tension=(0.5, 200.0)),
                 winch=Winch(0.05, gear_ratio=10.0))


def at_rest(robot, n=N):
    """n samples resting at home: t (n,), p, pdd, v, jerk (n, 3)."""
    return (np.linspace(0.0, 1.0, n), np.tile(robot.home, (n, 1)), np.zeros((n, 3)),
            np.zeros((n, 3)), np.zeros((n, 3)))


def smooth_bump(robot, rest=1.0, depth=2.7e-4, width=3e-3, at=0.55):
    """Rest at home for ``rest`` s but for a bump down and up of ``depth`` m,
    a Gaussian of ``width`` s at t = ``at``: its peak acceleration,
    depth / width^2 = 30 m/s^2 downwards at the centre, slackens the cables
    for a few ms, far from every row of a 10 Hz export."""
    home = np.asarray(robot.home, float)

    def func(t):
        u = (t - at) / width
        g = np.exp(-u ** 2 / 2)[:, None]
        z = np.array([0.0, 0.0, 1.0])
        u = u[:, None]
        p = home + depth * g * z
        v = depth * g * (-u / width) * z
        a = depth * g * (u ** 2 - 1) / width ** 2 * z
        j = depth * g * (3 * u - u ** 3) / width ** 3 * z
        return p, v, a, j

    return Trajectory(rest, func)


# ------------------------------------------------------------------ verify
def test_verify_accepts_lists_and_arrays(robot):
    t, p, a, v, j = at_rest(robot)
    assert verify(robot, t, p, a, v=v, jerk=j).feasible
    assert verify(robot, t.tolist(), p.tolist(), a.astype(int), v=v.tolist()).feasible
    assert verify(robot, [0.0], p[:1], a[:1]).samples == 1      # a single pose


@pytest.mark.parametrize("arg", ["p", "pdd", "v", "jerk"])
def test_verify_refuses_a_transposed_array(robot, arg):
    t, p, a, v, j = at_rest(robot)
    args = dict(p=p, pdd=a, v=v, jerk=j)
    args[arg] = args[arg].T
    with pytest.raises(InputError) as err:
        verify(robot, t, **args)
    text = str(err.value)
    assert isinstance(err.value, ValueError)
    assert err.value.key == (arg,)
    assert f"(3, {N})" in text and f"({N}, 3)" in text, text


@pytest.mark.parametrize("case, key, words", [
    ("t 2-D", "t", "must be 1-D, shape (N,), got shape (50, 1)"),
    ("t scalar", "t", "got shape ()"),
    ("p short", "p", "got shape (49, 3)"),
    ("pdd long", "pdd", "got shape (51, 3)"),
    ("v flat", "v", "got shape (3,)"),
    ("p four columns", "p", "got shape (50, 4)"),
    ("empty", "t", "no sample"),
    ("nan", "p", "non-finite value at sample 7"),
    ("inf t", "t", "non-finite value at sample 3"),
    ("text", "p", "real numbers, got a str"),
    ("complex", "pdd", "not complex128"),
    ("ragged", "jerk", "real numbers, got a list"),
    ("mapping", "v", "real numbers, got a dict"),
])
def test_verify_names_the_argument_and_the_shapes(robot, case, key, words):
    t, p, a, v, j = at_rest(robot)
    args = dict(t=t, p=p, pdd=a, v=v, jerk=j)
    if case == "t 2-D":
        args["t"] = t[:, None]
    elif case == "t scalar":
        args["t"] = 0.5
    elif case == "p short":
        args["p"] = p[:-1]
    elif case == "pdd long":
        args["pdd"] = np.vstack([a, a[:1]])
    elif case == "v flat":
        args["v"] = v[0]
    elif case == "p four columns":
        args["p"] = np.hstack([p, p[:, :1]])
    elif case == "empty":
        args = dict(t=[], p=np.zeros((0, 3)), pdd=np.zeros((0, 3)))
    elif case == "nan":
        args["p"] = p.copy()
        args["p"][7, 1] = np.nan
    elif case == "inf t":
        args["t"] = t.copy()
        args["t"][3] = np.inf
    elif case == "text":
        args["p"] = "abc"
    elif case == "complex":
        args["pdd"] = a + 1j
    elif case == "ragged":
        args["jerk"] = [[0.0, 0.0], [0.0]] * 25
    elif case == "mapping":
        args["v"] = {"x": 1}
    with pytest.raises(InputError) as err:
        verify(robot, **args)
    assert err.value.key == (key,)
    assert words in str(err.value), str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("missing", ["robot", "t", "p", "pdd"])
def test_verify_none_is_a_type_error(robot, missing):
    t, p, a, _, _ = at_rest(robot)
    args = dict(robot=robot, t=t, p=p, pdd=a)
    args[missing] = None
    with pytest.raises(TypeError, match=missing):
        verify(**args)


# ------------------------------------------------------------------ export_csv
def test_export_verifies_between_its_rows(robot, tmp_path):
    """At 10 Hz no row sees the 6 ms slack; the 2 kHz check does.  Forced, the
    sidecar says infeasible."""
    bump = smooth_bump(robot)
    rows = bump.sample(10.0)
    assert verify(robot, rows.t, rows.p, rows.a, v=rows.v, jerk=rows.j).feasible
    with pytest.raises(InfeasibleError) as err:
        export_csv(robot, bump, tmp_path / "b.csv", rate=10.0, simulate=False)
    assert err.value.report["tension"].margin < 0
    assert 0.54 < err.value.report["tension"].time < 0.56
    assert err.value.report.samples == int(bump.duration * VERIFY_RATE) + 1
    assert list(tmp_path.iterdir()) == []

    report = export_csv(robot, bump, tmp_path / "b.csv", rate=10.0, simulate=False, force=True)
    side = json.loads((tmp_path / "b.csv.json").read_text())
    assert not report.feasible
    assert side["feasible"] is False and side["forced"] is True
    assert side["samples"] == 11 and side["verification"]["samples"] == 2001


def test_export_at_a_fine_rate_checks_at_that_rate(robot, tmp_path):
    report = export_csv(robot, smooth_bump(robot, depth=1e-6), tmp_path / "f.csv", rate=4000.0,
                        simulate=False)
    assert report.feasible and report.samples == 4001
    assert json.loads((tmp_path / "f.csv.json").read_text())["feasible"] is True


@pytest.mark.parametrize("arg, value, kind", [
    ("robot", None, TypeError), ("robot", "robot.yaml", TypeError),
    ("trajectory", None, TypeError), ("trajectory", np.zeros((10, 3)), TypeError),
    ("path", None, TypeError), ("path", 3, TypeError),
    ("rate", None, TypeError), ("rate", "1000", TypeError), ("rate", [1000], TypeError),
    ("rate", True, TypeError), ("rate", 0, ValueError), ("rate", float("nan"), ValueError),
    ("rate", 5e-324, ValueError), ("path", "", ValueError), ("path", "x\0.csv", ValueError),
    ("path", b"x.csv", TypeError),
])
def test_export_refuses_wrong_arguments(robot, tmp_path, arg, value, kind):
    args = dict(robot=robot, trajectory=smooth_bump(robot, depth=1e-6), path=tmp_path / "x.csv",
                rate=100.0)
    args[arg] = value
    with pytest.raises(kind, match=arg if arg != "trajectory" else "trajectory"):
        export_csv(**args, simulate=False)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("arg, value", [("force", "no"), ("simulate", "yes"), ("force", None)])
def test_export_refuses_a_flag_that_is_not_a_bool(robot, tmp_path, arg, value):
    args = {"force": False, "simulate": False, arg: value}
    with pytest.raises(TypeError, match=arg):
        export_csv(robot, smooth_bump(robot, depth=1e-6), tmp_path / "x.csv", rate=100.0,
                   **args)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("folder", ["", "/"])
def test_export_refuses_a_folder_before_verifying(robot, tmp_path, folder):
    with pytest.raises(ValueError, match="folder"):
        export_csv(robot, smooth_bump(robot, depth=1e-6), str(tmp_path) + folder, rate=100.0,
                   simulate=False)
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ Trajectory.sample
@pytest.mark.parametrize("rate, kind", [
    (None, TypeError), ("100", TypeError), ([100], TypeError), (True, TypeError),
    (1j, TypeError), (np.array([100.0]), TypeError), (0, ValueError), (-1.0, ValueError),
    (float("nan"), ValueError), (float("inf"), ValueError), (1e300, ValueError),
    (5e-324, ValueError),
])
def test_sample_refuses_a_bad_rate(robot, rate, kind):
    with pytest.raises(kind, match="rate|samples"):
        smooth_bump(robot).sample(rate)


@pytest.mark.parametrize("t, kind", [
    (None, TypeError), ("x", TypeError), (float("nan"), ValueError),
    ([0.1, float("inf")], ValueError), ([[0.1, 0.2]], ValueError), (np.zeros((2, 2)), ValueError),
])
def test_evaluate_refuses_times_that_are_not_finite_numbers(robot, t, kind):
    with pytest.raises(kind, match="t "):
        smooth_bump(robot)(t)


@pytest.mark.parametrize("t", [[0.0, 0.5, 0.5, 1.0], [1.0, 0.5, 0.0]])
def test_verify_refuses_times_that_do_not_increase(robot, t):
    n = len(t)
    with pytest.raises(InputError, match="t: must increase strictly"):
        verify(robot, t, np.tile(robot.home, (n, 1)), np.zeros((n, 3)))


def test_sample_refuses_too_many_samples_before_making_them():
    def never(t):
        raise AssertionError("evaluated")
    with pytest.raises(ValueError, match="more than 1e\\+06"):
        Trajectory(MAX_SAMPLES / 100, never).sample(100.0)
    assert len(Trajectory(1.0, lambda t: (np.zeros((len(t), 3)),) * 4).sample(np.int64(7))) == 8


# ------------------------------------------------------------------ solve
@pytest.mark.parametrize("value", [None, str(P2P), 3, {"robot": {}}])
def test_solve_refuses_what_is_not_a_problem(value):
    with pytest.raises(TypeError, match="planner.Problem"):
        solve(value)


def test_solve_refuses_a_wrong_part(monkeypatch):
    prob = load_problem(P2P)
    with pytest.raises(TypeError, match="problem.robot"):
        solve(dataclasses.replace(prob, robot=None))
    with pytest.raises(TypeError, match="problem.motion"):
        solve(dataclasses.replace(prob, motion={"type": "point-to-point"}))


@pytest.mark.parametrize("target, key, words", [
    ([0.3, 0.1, 0.0], ("motion", "targets", 0), "plane Pi"),          # on Pi
    ([0.9, -0.4619, 0.0], ("motion", "targets", 0), "plane Pi"),      # a frame exit point
    ([1e308, 0.0, -1.2], ("motion", "targets", 0, 0), "less than or equal to 1000"),
    ([float("nan"), 0.0, -1.2], ("motion", "targets", 0, 0), "finite"),
])
def test_solve_checks_a_problem_changed_in_code(target, key, words):
    """Before, these went past validation into the planner: a traceback
    ("pdd holds non-finite values") from the pendulum acceleration on Pi."""
    prob = load_problem(P2P)
    changed = dataclasses.replace(prob, motion=prob.motion.model_copy(update={"targets": [target]}))
    with pytest.raises(InputError) as err:
        solve(changed)
    assert err.value.key == key and words in str(err.value), str(err.value)
    assert str(err.value).startswith(str(P2P))


@pytest.mark.parametrize("key, value", [("start", "x"), ("targets", np.zeros((1, 3))),
                                        ("objective", 3)])
def test_a_field_of_the_wrong_type_set_in_code_is_refused_without_warnings(key, value):
    """pydantic warned (UserWarning, "serialized value may not be as
    expected") on its way to the schema's refusal."""
    import warnings
    prob = load_problem(P2P)
    setattr(prob.motion, key, value)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InputError, match=key):
            solve(prob)


def test_solve_checks_the_work_of_a_problem_changed_in_code():
    prob = load_problem(CIRCLE)
    busy = dataclasses.replace(prob, motion=prob.motion.model_copy(update={"cycles": 1000}),
                               output=prob.output.model_copy(update={"rate": 100_000.0}))
    with pytest.raises(InputError, match="too much work"):
        solve(busy)


# ------------------------------------------------------------------ bounded checks
def test_check_refuses_a_huge_verification_before_sampling(robot):
    def never(t):
        raise AssertionError("sampled")
    with pytest.raises(InputError) as err:
        check(robot, Trajectory(1e4, never), 1000.0)
    text = str(err.value)
    assert "10000 s" in text and "2000 Hz" in text and "2e+07 samples" in text, text
    assert "1e+06" in text


def test_a_rest_move_too_long_to_verify_is_refused(robot):
    with pytest.raises(InputError, match="too much work"):
        transitions.verified_rest_move(robot, [0.0, 0.0, -1.0], [900.0, 0.0, -1.0], 1000.0)


def test_the_rest_move_halving_stops_at_the_work_bound(robot, monkeypatch):
    """Each try halves the limits; a try whose check would pass the bound
    is not made: the slowest verified try's report comes back."""
    bad = verify(robot, [0.0], [[0.0, 0.0, 5.0]], [[0.0, 0.0, 0.0]])     # above Pi
    durations = []

    def infeasible(robot_, move, rate):
        durations.append(move.duration)
        return bad
    monkeypatch.setattr(transitions, "check", infeasible)
    monkeypatch.setattr(bounds, "MAX_SAMPLES", 1e4)
    move, report = transitions.verified_rest_move(robot, robot.home, robot.home + [0.5, 0, 0],
                                                  1000.0)
    assert move is None and report is bad
    assert 1 <= len(durations) < 8
    assert durations[-1] * VERIFY_RATE < 1e4 <= 3 * durations[-1] * VERIFY_RATE


# ------------------------------------------------------------------ real numbers only
FRAME, PLATFORM = triangle_hexagon_layout(1.2, 0.7)


def points(robot, n=6):
    """n positions near home, m, shape (n, 3)."""
    return robot.home + np.linspace(-0.05, 0.05, 3 * n).reshape(n, 3)


def still(t):
    """A motion resting at z = -1 m: func(t) of a Trajectory."""
    zero = np.zeros((len(t), 3))
    return zero + [0.0, 0.0, -1.0], zero, zero, zero


#: (caller, argument, its good value from the robot, the call with the value
#: x in its place): every public function and class that takes arrays or
#: numbers, and the kinetostatics and workspace functions they use.
GUARDED = [
    ("cable_tensions", "p", points, lambda r, x: r.cable_tensions(x, np.zeros((6, 3)))),
    ("cable_tensions", "pdd", lambda r: np.ones((6, 3)),
     lambda r, x: r.cable_tensions(points(r), x)),
    ("mu", "p", points, lambda r, x: r.mu(x, np.zeros((6, 3)))),
    ("mu", "pdd", lambda r: np.ones((6, 3)), lambda r, x: r.mu(points(r), x)),
    ("total_tensions", "p", points, lambda r, x: r.total_tensions(x, np.zeros(3))),
    ("tension_ratios", "pdd", lambda r: np.ones(3), lambda r, x: r.tension_ratios(points(r), x)),
    ("cable_lengths", "p", points, lambda r, x: r.cable_lengths(x)),
    ("height_below_plane", "p", points, lambda r, x: r.height_below_plane(x)),
    ("constraint_index", "p", points, lambda r, x: kinetostatics.constraint_index(r, x)),
    ("evaluate", "pdd", lambda r: np.ones((6, 3)),
     lambda r, x: kinetostatics.evaluate(r, points(r), x).tensions),
    ("in_static_workspace", "p", points, lambda r, x: workspace.in_static_workspace(r, x)),
    ("in_static_workspace", "tension_min", lambda r: 0.5,
     lambda r, x: workspace.in_static_workspace(r, points(r), x)),
    ("in_prism", "p", points, lambda r, x: workspace.in_prism(r, x)),
    ("in_reachable_workspace", "p", points, lambda r, x: workspace.in_reachable_workspace(r, x)),
    ("quadric_value", "p", points, lambda r, x: workspace.quadric_value(r, x)),
    ("forward_kinematics", "rho", lambda r: r.cable_lengths(points(r)),
     lambda r, x: forward_kinematics(r, x)),
    ("Sampled", "t", lambda r: np.linspace(0.0, 1.0, 6),
     lambda r, x: Sampled(x, points(r), np.zeros((6, 3))).p),
    ("Sampled", "p", points,
     lambda r, x: Sampled(np.linspace(0.0, 1.0, 6), x, np.zeros((6, 3))).p),
    ("Sampled", "v", lambda r: np.zeros((6, 3)),
     lambda r, x: Sampled(np.linspace(0.0, 1.0, 6), points(r), x).v),
    ("Sampled", "a", lambda r: np.zeros((6, 3)),
     lambda r, x: Sampled(np.linspace(0.0, 1.0, 6), points(r), np.zeros((6, 3)), x).a),
    ("Trajectory", "duration", lambda r: 2.0, lambda r, x: Trajectory(x, still).duration),
    ("Trajectory.evaluate", "t", lambda r: np.linspace(0.0, 1.0, 6),
     lambda r, x: Trajectory(1.0, still)(x).p),
    ("Robot", "frame", lambda r: FRAME, lambda r, x: Robot(x, PLATFORM, 2.0).astar),
    ("Robot", "platform", lambda r: PLATFORM, lambda r, x: Robot(FRAME, x, 2.0).astar),
    ("Robot", "mass", lambda r: 2.0, lambda r, x: Robot(FRAME, PLATFORM, x).mass),
    ("Robot", "gravity", lambda r: 9.81, lambda r, x: Robot(FRAME, PLATFORM, 2.0, x).gravity),
    ("Robot", "home", lambda r: r.home, lambda r, x: Robot(FRAME, PLATFORM, 2.0, home=x).home),
    ("Robot", "inertia", lambda r: np.array([0.1, 0.1, 0.2]),
     lambda r, x: Robot(FRAME, PLATFORM, 2.0, inertia=x).inertia),
    ("Robot", "com_offset", lambda r: np.array([0.0, 0.0, 0.01]),
     lambda r, x: Robot(FRAME, PLATFORM, 2.0, com_offset=x).com_offset),
    ("triangle_hexagon_layout", "frame_side", lambda r: 1.2,
     lambda r, x: triangle_hexagon_layout(x, 0.7)[0]),
    ("triangle_hexagon_layout", "platform_radius", lambda r: 0.7,
     lambda r, x: triangle_hexagon_layout(1.2, x)[1]),
    ("triangle_hexagon_layout", "frame_height", lambda r: 0.5,
     lambda r, x: triangle_hexagon_layout(1.2, 0.7, x)[0]),
    ("Limits", "tension", lambda r: np.array([0.5, 200.0]),
     lambda r, x: Limits(tension=x).tension),
    ("Limits", "cable_length", lambda r: np.array([0.2, 5.0]),
     lambda r, x: Limits(cable_length=x).cable_length),
    ("Limits", "singularity_margin", lambda r: 0.05, lambda r, x: Limits(singularity_margin=x)),
    ("Limits", "constraint_margin", lambda r: 0.02, lambda r, x: Limits(constraint_margin=x)),
    ("Limits", "cable_clearance", lambda r: 0.005, lambda r, x: Limits(cable_clearance=x)),
    ("Winch", "drum_radius", lambda r: 0.05, lambda r, x: Winch(x)),
    ("Winch", "pitch", lambda r: 0.01, lambda r, x: Winch(0.05, pitch=x)),
    ("Winch", "gear_ratio", lambda r: 10.0, lambda r, x: Winch(0.05, gear_ratio=x)),
    ("Winch", "max_speed", lambda r: 500.0, lambda r, x: Winch(0.05, max_speed=x)),
    ("Winch", "max_acceleration", lambda r: 1e4, lambda r, x: Winch(0.05, max_acceleration=x)),
    ("Winch", "max_jerk", lambda r: 1e6, lambda r, x: Winch(0.05, max_jerk=x)),
]
GUARDED_IDS = [f"{caller}-{name}" for caller, name, _, _ in GUARDED]


def hostile(kind, good):
    """``good`` made complex (a zero imaginary part: numpy's cast would
    even be exact), an object array of its floats, or text; and the dtype
    the refusal names."""
    good = np.asarray(good, dtype=float)
    if kind == "complex":
        return good.astype(complex), "complex128"
    if kind == "object":
        return good.astype(object), "object"
    if good.ndim == 0:
        return str(float(good)), "str"                   # "2.0": float() took it
    return good.astype(str), "<U"


@pytest.mark.parametrize("kind", ["complex", "object", "text"])
@pytest.mark.parametrize("caller, name, good, call", GUARDED, ids=GUARDED_IDS)
def test_every_entry_point_refuses_what_is_not_real_naming_the_argument(robot, caller, name,
                                                                        good, call, kind):
    bad, dtype = hostile(kind, good(robot))
    with warnings.catch_warnings():
        warnings.simplefilter("error")                     # no ComplexWarning on the way
        with pytest.raises(TypeError) as err:
            call(robot, bad)
    text = str(err.value)
    assert text.startswith(f"{caller}: {name} must be "), text
    assert "real number" in text or "times" in text, text
    assert f"got {dtype}" in text, text


@pytest.mark.parametrize("caller, name, good, call", GUARDED, ids=GUARDED_IDS)
def test_every_entry_point_takes_a_list_of_floats_as_before(robot, caller, name, good, call):
    value = np.asarray(good(robot), dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        from_list = call(robot, value.tolist())             # a float for a number
        from_array = call(robot, value)
    np.testing.assert_array_equal(from_list, from_array)


def test_integers_and_booleans_are_still_real_numbers(robot):
    p = points(robot)
    tau = robot.cable_tensions(p, np.zeros((6, 3)))
    np.testing.assert_array_equal(robot.cable_tensions(p, np.zeros((6, 3), dtype=int)), tau)
    np.testing.assert_array_equal(robot.cable_tensions(p.tolist(), [[False] * 3] * 6), tau)
    assert workspace.in_static_workspace(robot, p, 0).all()
    assert Robot(FRAME, PLATFORM, 2).mass == 2.0 and Trajectory(1, still).duration == 1.0
    assert Sampled(np.arange(6), p, np.zeros((6, 3), dtype=int)).duration == 5.0


def test_the_guard_is_a_dtype_check():
    """No copy of a float array (the verifier's chunks pass through it), a
    float array from a list, and the dtype alone decides: an object array of
    floats is refused, a Python number other than float is not."""
    from fractions import Fraction
    x = np.zeros((4, 3))
    assert real_array(x, "p", "f") is x
    assert real_array([1, 2], "p", "f").dtype == float
    with pytest.raises(TypeError, match="^f: p must be an array of real numbers, got object$"):
        real_array(np.array([1.0, 2.0], dtype=object), "p", "f")
    with pytest.raises(TypeError, match="^f: p must be an array of real numbers, got None$"):
        real_array(None, "p", "f")
    assert real_number(Fraction(1, 2), "m", "f") == 0.5 and real_number(np.int8(3), "m", "f") == 3
    with pytest.raises(TypeError, match="^f: m must be a real number, got a list of shape"):
        real_number([2.0], "m", "f")


def test_a_ragged_inertia_is_still_an_input_error():
    with pytest.raises(InputError) as err:
        Robot(FRAME, PLATFORM, 2.0, inertia=[[0.1, 0.0, 0.0], [0.0, 0.1]])
    assert err.value.key == ("robot", "inertia")


def test_verify_converts_an_object_array_of_numbers_and_refuses_one_with_complex(robot):
    """verify keeps its own contract (docs/api.md): an InputError for what is
    not real, an object array converted when its elements are numbers."""
    t, p, a, _, _ = at_rest(robot)
    assert verify(robot, t, p.astype(object), a).feasible
    with pytest.raises(InputError) as err:
        verify(robot, t, p, a.astype(object) + 1j)
    assert err.value.key == ("pdd",) and "real numbers" in str(err.value)
