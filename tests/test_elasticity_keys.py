"""robot.elasticity, robot.inertia, robot.com_offset: defaults, forms, round
trips, and one clear error (key path and value) for each bad input."""

import copy
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from planner import InputError, Robot

from planner.files import schema
from planner.files import bounds
from planner.robot.hardware import DEFAULT_DAMPING, DEFAULT_STIFFNESS, Elasticity, plate_inertia
from planner.robot.robot import triangle_hexagon_layout

BASE = {"mass": 2.0, "layout": {"frame_side": 1.2, "platform_radius": 0.7},
        "limits": {"tension": [1.0, 150.0]}}


def robot_with(**keys):
    d = copy.deepcopy(BASE)
    d.update(keys)
    return Robot.from_dict(d)


def error_of(**keys):
    with pytest.raises(InputError) as info:
        robot_with(**keys)
    return info.value


def test_defaults():
    robot = robot_with()
    assert isinstance(robot.elasticity, Elasticity)
    assert robot.elasticity.stiffness.shape == (6,)
    assert DEFAULT_STIFFNESS == 1.0e5 and np.all(robot.elasticity.stiffness == DEFAULT_STIFFNESS)
    assert robot.elasticity.damping == DEFAULT_DAMPING == 0.05
    assert robot.inertia.shape == (3, 3)
    np.testing.assert_allclose(robot.inertia, plate_inertia(robot.platform, robot.mass))
    assert robot.com_offset.shape == (3,) and np.all(robot.com_offset == 0)
    # The schema's defaults are the module constants.
    spec = schema.ElasticitySpec()
    assert spec.stiffness == DEFAULT_STIFFNESS and spec.damping == DEFAULT_DAMPING
    # A bare Robot gets the same defaults.
    bare = Robot(robot.frame, robot.platform, 2.0)
    assert bare.elasticity == robot.elasticity
    np.testing.assert_allclose(bare.inertia, robot.inertia)
    assert np.all(bare.com_offset == 0)


def test_plate_inertia_is_the_thin_hexagon():
    frame, platform = triangle_hexagon_layout(1.6, 0.9)
    inertia = plate_inertia(platform, 2.0)
    # Sec. 7 robot: 2 kg, R = 0.9 m.
    np.testing.assert_allclose(inertia, np.diag([0.3375, 0.3375, 0.675]))
    # R is the largest horizontal distance: a vertical offset does not count.
    lifted = platform + [0.0, 0.0, 0.2]
    np.testing.assert_allclose(plate_inertia(lifted, 2.0), inertia)
    np.testing.assert_allclose(plate_inertia(platform, 4.0), 2 * inertia)


def test_empty_elasticity_mapping_takes_the_defaults():
    assert robot_with(elasticity=None).elasticity == Elasticity()
    assert robot_with(elasticity={}).elasticity == Elasticity()
    assert robot_with(elasticity={"damping": 0.0}).elasticity == Elasticity(damping=0.0)


def test_one_stiffness_or_six():
    one = robot_with(elasticity={"stiffness": 2.0e5, "damping": 0.1}).elasticity
    assert np.all(one.stiffness == 2.0e5) and one.stiffness.shape == (6,) and one.damping == 0.1
    six = [1e5, 1.1e5, 1.2e5, 1.3e5, 1.4e5, 1.5e5]
    got = robot_with(elasticity={"stiffness": six}).elasticity
    assert got.stiffness.tolist() == six and got.damping == DEFAULT_DAMPING
    assert robot_with(elasticity={"stiffness": 300000}).elasticity.stiffness[0] == 3e5


def test_elasticity_is_frozen():
    e = Elasticity(1.5e5, 0.02)
    with pytest.raises(dataclasses.FrozenInstanceError):
        e.damping = 0.1
    with pytest.raises(ValueError):
        e.stiffness[0] = 1.0                          # read-only array
    assert e == Elasticity([1.5e5] * 6, 0.02) and hash(e) == hash(Elasticity([1.5e5] * 6, 0.02))
    assert e != Elasticity(1.5e5, 0.03)


def test_three_principal_values_or_a_matrix():
    diag = robot_with(inertia=[0.05, 0.06, 0.1])
    np.testing.assert_array_equal(diag.inertia, np.diag([0.05, 0.06, 0.1]))
    full = [[0.05, 0.001, 0.0], [0.001, 0.06, -0.002], [0.0, -0.002, 0.1]]
    np.testing.assert_array_equal(robot_with(inertia=full).inertia, full)
    assert robot_with(com_offset=[0.01, -0.002, 0.003]).com_offset.tolist() == [0.01, -0.002, 0.003]


def test_to_dict_round_trip_keeps_the_new_fields():
    robot = robot_with(elasticity={"stiffness": [1e5, 1.1e5, 1.2e5, 1.3e5, 1.4e5, 1.5e5],
                                   "damping": 0.02},
                       inertia=[[0.05, 0.001, 0.0], [0.001, 0.06, 0.0], [0.0, 0.0, 0.1]],
                       com_offset=[0.01, 0.0, -0.005])
    data = robot.to_dict()
    assert data["elasticity"] == {"stiffness": [1e5, 1.1e5, 1.2e5, 1.3e5, 1.4e5, 1.5e5],
                                  "damping": 0.02}
    assert data["inertia"] == [[0.05, 0.001, 0.0], [0.001, 0.06, 0.0], [0.0, 0.0, 0.1]]
    assert data["com_offset"] == [0.01, 0.0, -0.005]
    again = Robot.from_dict(data)
    assert again.elasticity == robot.elasticity
    np.testing.assert_array_equal(again.inertia, robot.inertia)
    np.testing.assert_array_equal(again.com_offset, robot.com_offset)
    # And the defaults round-trip too.
    plain = robot_with()
    again = Robot.from_dict(plain.to_dict())
    assert again.elasticity == plain.elasticity
    np.testing.assert_array_equal(again.inertia, plain.inertia)


SIX = [1e5] * 6


def _with(index, value, base=SIX):
    out = list(base)
    out[index] = value
    return out


@pytest.mark.parametrize("keys, key, value, words", [
    ({"elasticity": {"stiffness": 0.0}}, ("elasticity", "stiffness"), 0.0, "greater than 0"),
    ({"elasticity": {"stiffness": -1e5}}, ("elasticity", "stiffness"), -1e5, "greater than 0"),
    ({"elasticity": {"stiffness": _with(3, -1.0)}}, ("elasticity", "stiffness", 3), -1.0,
     "greater than 0"),
    ({"elasticity": {"stiffness": _with(5, 0.0)}}, ("elasticity", "stiffness", 5), 0.0,
     "greater than 0"),
    ({"elasticity": {"stiffness": SIX[:5]}}, ("elasticity", "stiffness"), SIX[:5], "at least 6"),
    ({"elasticity": {"stiffness": SIX + [1e5]}}, ("elasticity", "stiffness"), SIX + [1e5],
     "at most 6"),
    ({"elasticity": {"stiffness": math.inf}}, ("elasticity", "stiffness"), math.inf, "finite"),
    ({"elasticity": {"stiffness": _with(1, math.nan)}}, ("elasticity", "stiffness", 1), None,
     "finite"),
    ({"elasticity": {"stiffness": "stiff"}}, ("elasticity", "stiffness"), "stiff", "list of six"),
    ({"elasticity": {"stiffness": True}}, ("elasticity", "stiffness"), True, "valid number"),
    ({"elasticity": {"damping": -0.01}}, ("elasticity", "damping"), -0.01,
     "greater than or equal to 0"),
    ({"elasticity": {"damping": math.nan}}, ("elasticity", "damping"), None, "finite"),
    ({"elasticity": {"dampng": 0.1}}, ("elasticity", "dampng"), None, "unknown key"),
    ({"elasticity": 1e5}, ("elasticity",), 1e5, "valid dictionary"),
    ({"inertia": [0.05, 0.0, 0.1]}, ("inertia", 1), 0.0, "greater than 0"),
    ({"inertia": [0.05, -0.05, 0.1]}, ("inertia", 1), -0.05, "greater than 0"),
    ({"inertia": [0.05, 0.1]}, ("inertia",), [0.05, 0.1], "at least 3"),
    ({"inertia": [0.05, 0.05, 0.1, 0.1]}, ("inertia",), [0.05, 0.05, 0.1, 0.1], "at most 3"),
    ({"inertia": 0.1}, ("inertia",), 0.1, "3x3 matrix"),
    ({"inertia": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]}, ("inertia",), None, "at least 3"),
    ({"inertia": [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]}, ("inertia", 0), None, "at least 3"),
    ({"inertia": [[1.0, 0.0, 0.0], [0.0, math.inf, 0.0], [0.0, 0.0, 1.0]]}, ("inertia", 1, 1),
     math.inf, "finite"),
    ({"inertia": [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}, ("inertia",),
     [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "symmetric"),
    ({"inertia": [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}, ("inertia",),
     [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "positive definite"),
    ({"inertia": [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]}, ("inertia",), None,
     "positive definite"),
    ({"com_offset": [0.0, 0.0]}, ("com_offset",), [0.0, 0.0], "at least 3"),
    ({"com_offset": [0.0, math.nan, 0.0]}, ("com_offset", 1), None, "finite"),
    ({"com_offset": None}, ("com_offset",), None, "valid list"),
])
def test_bad_inputs_name_the_key_and_value(keys, key, value, words):
    err = error_of(**keys)
    assert err.key == ("robot",) + key, str(err)
    assert words in str(err), str(err)
    assert "\n" not in str(err)
    if value is not None:
        assert err.value == value, str(err)


def test_bad_input_under_another_prefix():
    d = copy.deepcopy(BASE)
    d["elasticity"] = {"stiffness": _with(2, -3.0)}
    with pytest.raises(InputError) as info:
        Robot.from_dict(d, prefix=("base", "robot"))
    assert info.value.key == ("base", "robot", "elasticity", "stiffness", 2)
    d = copy.deepcopy(BASE)
    d["inertia"] = [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    with pytest.raises(InputError) as info:
        Robot.from_dict(d, prefix=("base", "robot"))
    assert info.value.key == ("base", "robot", "inertia")


def test_direct_construction_checks_too():
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    with pytest.raises(InputError) as info:
        Elasticity(_with(4, -1.0))
    assert info.value.key == ("robot", "elasticity", "stiffness", 4)
    with pytest.raises(InputError) as info:
        Elasticity(-1.0)
    assert info.value.key == ("robot", "elasticity", "stiffness")
    with pytest.raises(InputError) as info:
        Elasticity([1e5] * 4)
    assert info.value.key == ("robot", "elasticity", "stiffness")
    with pytest.raises(InputError) as info:
        Elasticity(damping=-0.1)
    assert info.value.key == ("robot", "elasticity", "damping")
    with pytest.raises(InputError) as info:
        Robot(frame, platform, 2.0, inertia=[[1, 0, 0], [0, -1, 0], [0, 0, 1]])
    assert info.value.key == ("robot", "inertia") and "positive definite" in info.value.message
    with pytest.raises(InputError) as info:
        Robot(frame, platform, 2.0, inertia=[1.0, 0.0, 1.0])
    assert info.value.key == ("robot", "inertia", 1)
    with pytest.raises(InputError) as info:
        Robot(frame, platform, 2.0, com_offset=[0.0, np.inf, 0.0])
    assert info.value.key == ("robot", "com_offset")
    with pytest.raises(TypeError):
        Robot(frame, platform, 2.0, elasticity=1e5)
    robot = Robot(frame, platform, 2.0, elasticity=Elasticity(2e5), inertia=[0.1, 0.1, 0.2],
                  com_offset=[0.0, 0.0, 0.01])
    assert np.all(robot.elasticity.stiffness == 2e5)
    np.testing.assert_array_equal(robot.inertia, np.diag([0.1, 0.1, 0.2]))


def test_messages_in_a_file_name_the_line(tmp_path):
    text = """robot:
  mass: 2.0
  layout: {frame_side: 1.2, platform_radius: 0.7}
  limits:
    tension: [1.0, 150.0]
  elasticity:
    stiffness: [1.0e+5, 1.0e+5, 1.0e+5, -2.0, 1.0e+5, 1.0e+5]
"""
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        Robot.from_yaml(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}:7: robot.elasticity.stiffness[3] = -2.0:"), msg
    path.write_text(text.replace("-2.0", "1.0e+5")
                    + "  inertia: [[1, 2, 0], [2, 1, 0], [0, 0, 1]]\n")
    with pytest.raises(InputError) as info:
        Robot.from_yaml(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}:8: robot.inertia = [[1.0, 2.0, 0.0]"), msg


# ------------------------------------------------------------ properties
positive = st.floats(min_value=0.0, max_value=bounds.MAX_STIFFNESS, exclude_min=True,
                     allow_nan=False, allow_infinity=False)
not_positive = st.one_of(st.floats(max_value=0.0, allow_nan=False, allow_infinity=False),
                         st.just(-math.inf))


@settings(max_examples=100, deadline=None)
@given(stiffness=st.lists(positive, min_size=6, max_size=6),
       damping=st.floats(min_value=0.0, max_value=10.0),
       inertia=st.lists(positive, min_size=3, max_size=3))
def test_any_positive_stiffness_and_diagonal_inertia_round_trip(stiffness, damping, inertia):
    robot = robot_with(elasticity={"stiffness": stiffness, "damping": damping}, inertia=inertia)
    assert robot.elasticity.stiffness.tolist() == stiffness
    assert robot.elasticity.damping == damping
    np.testing.assert_array_equal(robot.inertia, np.diag(inertia))
    again = Robot.from_dict(robot.to_dict())
    assert again.elasticity == robot.elasticity
    np.testing.assert_array_equal(again.inertia, robot.inertia)
    np.testing.assert_array_equal(again.com_offset, robot.com_offset)


@settings(max_examples=100, deadline=None)
@given(stiffness=st.lists(positive, min_size=6, max_size=6),
       index=st.integers(min_value=0, max_value=5), bad=not_positive)
def test_any_non_positive_stiffness_is_rejected_by_its_index(stiffness, index, bad):
    stiffness[index] = bad
    err = error_of(elasticity={"stiffness": stiffness})
    assert err.key == ("robot", "elasticity", "stiffness", index), str(err)
    assert err.value == bad
    with pytest.raises(InputError) as info:                 # and direct construction
        Elasticity(stiffness)
    assert info.value.key == ("robot", "elasticity", "stiffness", index)


def test_exponent_numbers_read_as_numbers():
    from planner.files.yamlio import parse_yaml
    doc = parse_yaml("a: 1e5\nb: 1.0e5\nc: -2.5E-3\nd: 1.0e+5\ne: '1e5'\nf: .5e1\ng: 1_000\n")
    assert doc.data == {"a": 1e5, "b": 1e5, "c": -2.5e-3, "d": 1e5, "e": "1e5", "f": 5.0,
                        "g": 1000}
    assert all(isinstance(doc.data[k], float) for k in "abcdf")
