"""Robot construction and validation: one clear error for each bad input."""

import numpy as np
import pytest

from planner import InputError, Robot, triangle_hexagon_layout
from planner.files.yamlio import parse_yaml

from conftest import general_geometry


def robot_dict(frame=None, platform=None, **extra):
    if frame is None:
        frame, platform = triangle_hexagon_layout(1.2, 0.7)
    d = {"mass": 2.0,
         "cables": [{"frame": list(map(float, frame[i])), "platform": list(map(float, platform[i]))}
                    for i in range(6)],
         "limits": {"tension": [1.0, 150.0]}}
    d.update(extra)
    return d


def error_of(d):
    with pytest.raises(InputError) as info:
        Robot.from_dict(d)
    return info.value


def test_layout_generator_matches_section7():
    frame, platform = triangle_hexagon_layout(1.2, 0.7, frame_height=0.5)
    robot = Robot(frame, platform, 2.0)
    assert robot.special and np.allclose(robot.sigma, 0.5)
    # A* at the side midpoints: equilateral, at distance inradius from the centre.
    inradius = 1.2 / (2 * np.sqrt(3))
    assert np.allclose(np.linalg.norm(robot.astar[:, :2], axis=1), inradius)
    sides = np.linalg.norm(robot.astar - np.roll(robot.astar, 1, axis=0), axis=1)
    assert np.allclose(sides, 0.6)
    # regular hexagon platform of radius 0.7
    assert np.allclose(np.linalg.norm(platform, axis=1), 0.7)
    angles = np.sort(np.degrees(np.arctan2(platform[:, 1], platform[:, 0])) % 360)
    assert np.allclose(np.diff(angles), 60)
    assert np.allclose(frame[:, 2], 0.5) and np.allclose(robot.plane_normal, [0, 0, 1])


def test_from_dict_layout_and_cables_agree():
    r1 = Robot.from_dict({"mass": 2.0, "layout": {"frame_side": 1.2, "platform_radius": 0.7},
                          "limits": {"tension": [1.0, 150.0]}})
    r2 = Robot.from_dict(robot_dict())
    assert np.allclose(r1.frame, r2.frame) and np.allclose(r1.platform, r2.platform)


def test_numbers_typed_to_six_decimals_pass():
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    robot = Robot.from_dict(robot_dict(np.round(frame, 6), np.round(platform, 6)))
    assert robot.special


def test_always_crossing_layout_rejected():
    err = error_of({"mass": 2.0, "layout": {"frame_side": 1.2, "platform_radius": 0.3},
                    "limits": {"tension": [1.0, 150.0]}})
    assert err.key == ("robot", "layout", "platform_radius") and "cross" in err.message
    frame, platform = triangle_hexagon_layout(2.4, 0.3)
    err = error_of(robot_dict(frame, platform))
    assert "cross each other at every pose" in err.message


@pytest.mark.parametrize("mutate, key, words", [
    (lambda d: d["cables"].pop(), ("robot", "cables"), "at least 6"),
    (lambda d: d["cables"].append(d["cables"][0]), ("robot", "cables"), "at most 6"),
    (lambda d: d["cables"][2].update(frame=[1.0, 2.0]), ("robot", "cables", 2, "frame"),
     "at least 3"),
    (lambda d: d["cables"][2]["frame"].__setitem__(1, "0.5"), ("robot", "cables", 2, "frame", 1),
     "valid number"),
    (lambda d: d["cables"][2]["frame"].__setitem__(1, float("nan")),
     ("robot", "cables", 2, "frame", 1), "finite"),
    (lambda d: d["cables"][2]["frame"].__setitem__(1, float("inf")),
     ("robot", "cables", 2, "frame", 1), "finite"),
    (lambda d: d.update(mass="2"), ("robot", "mass"), "valid number"),
    (lambda d: d.update(mass=True), ("robot", "mass"), "valid number"),
    (lambda d: d.update(mass=-1.0), ("robot", "mass"), "greater than 0"),
    (lambda d: d["limits"].update(tension=[150.0, 1.0]), ("robot", "limits", "tension"),
     "min < max"),
    (lambda d: d["limits"].update(tension=[-1.0, 1.0]), ("robot", "limits", "tension"), ">= 0"),
    (lambda d: d["limits"].update(tension=[None, 150.0]), ("robot", "limits", "tension"),
     "only the maximum may be null"),
    (lambda d: d["limits"].update(cable_length=[0.5, None]),
     ("robot", "limits", "cable_length", 1), "valid number"),
    (lambda d: d["limits"].update(cable_length=[4.0, 0.5]), ("robot", "limits", "cable_length"),
     "min < max"),
    (lambda d: d["limits"].update(singularity_margin=-0.1),
     ("robot", "limits", "singularity_margin"), "greater than or equal"),
    (lambda d: d.update(colour="red"), ("robot", "colour"), "unknown key"),
    (lambda d: d.pop("limits"), ("robot", "limits"), "missing"),
    (lambda d: d.update(layout={"frame_side": 1.2, "platform_radius": 0.7}), ("robot",),
     "exactly one"),
    (lambda d: d["cables"][3]["frame"].__setitem__(0, d["cables"][3]["frame"][0] + 1e-3),
     ("robot", "cables", 3), "parallelogram"),
])
def test_bad_robot_inputs(mutate, key, words):
    d = robot_dict()
    mutate(d)
    err = error_of(d)
    assert err.key == key, str(err)
    assert words in str(err)
    assert "\n" not in str(err)


def test_no_upper_tension_limit():
    """tension: [min, null] is the paper's model: taut cables, no maximum."""
    d = robot_dict()
    d["limits"]["tension"] = [1.0, None]
    assert Robot.from_dict(d).limits.tension == (1.0, np.inf)


def test_collinear_astar_rejected():
    astar = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]])
    b = np.random.default_rng(0).uniform(-0.2, 0.2, (6, 3))
    err = error_of(robot_dict(astar[np.arange(6) // 2] + b, b))
    assert "collinear" in err.message


def test_vertical_plane_rejected():
    astar = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1.0]])
    b = np.random.default_rng(0).uniform(-0.2, 0.2, (6, 3))
    assert "vertical" in error_of(robot_dict(astar[np.arange(6) // 2] + b, b)).message


def test_zero_d_rejected():
    a, b = general_geometry(0)
    astar = a[0::2] - b[0::2]
    b[3] = b[2]
    a = astar[np.arange(6) // 2] + b
    assert "same platform point" in error_of(robot_dict(a, b)).message


def test_all_d_parallel_rejected():
    a, b = general_geometry(0)
    astar = a[0::2] - b[0::2]
    b = np.array([[0.1, 0, 0], [-0.1, 0, 0], [0.2, 0.05, 0], [0.0, 0.05, 0], [0.05, -0.1, 0.02],
                  [-0.25, -0.1, 0.02]])
    err = error_of(robot_dict(astar[np.arange(6) // 2] + b, b))
    assert "parallel" in err.message and "singular" in err.message


def test_architecturally_singular_cone_rejected():
    # Lines a*_k + beta d_k through one common point make Sigma all of space (Sec. 5).
    a, b = general_geometry(0)
    astar = a[0::2] - b[0::2]
    apex = astar.mean(axis=0) + [0.05, -0.02, -0.9]
    d = 0.3 * (apex - astar)
    b = np.empty((6, 3))
    offset = np.random.default_rng(1).uniform(-0.1, 0.1, (3, 3))
    b[0::2] = 0.6 * d + offset
    b[1::2] = -0.4 * d + offset
    err = error_of(robot_dict(astar[np.arange(6) // 2] + b, b))
    assert "architecturally singular" in err.message


def test_home_outside_sew_rejected():
    err = error_of(robot_dict(home=[3.0, 0.0, -1.0]))
    assert err.key == ("robot", "home") and "static workspace" in err.message


def test_default_home_is_at_rest_inside_the_sew():
    from importlib import resources
    from planner.robot.workspace import in_static_workspace
    robot = Robot.from_dict(robot_dict())
    assert in_static_workspace(robot, robot.home)[0]
    assert np.allclose(robot.home[:2], robot.plane_point[:2])      # symmetric: the centroid
    for name in ("robot_sec7.yaml", "robot_general.yaml"):
        robot = Robot.from_yaml(resources.files("planner") / "templates" / name)
        assert in_static_workspace(robot, robot.home, robot.limits.tension[0])[0], name


def test_errors_name_the_file_and_line(tmp_path):
    text = """robot:
  mass: 2.0
  layout: {frame_side: 1.2, platform_radius: 0.7}
  limits:
    tension: [1.0, "lots"]
"""
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        Robot.from_yaml(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}:5: robot.limits.tension[1] = 'lots'"), msg


def test_duplicate_yaml_key_rejected():
    with pytest.raises(InputError) as info:
        parse_yaml("robot:\n  mass: 1\n  mass: 2\n", "f.yaml")
    assert info.value.line == 3 and "duplicate" in str(info.value)


def test_yaml_syntax_error_has_line():
    with pytest.raises(InputError) as info:
        parse_yaml("robot:\n  mass: [1, 2\n  x: 3\n", "f.yaml")
    assert info.value.line is not None and "YAML syntax error" in str(info.value)


def test_hostile_yaml_is_bad_input():
    with pytest.raises(InputError) as info:
        parse_yaml("a: &a [*a]\n", "f.yaml")
    assert "recursive alias" in str(info.value)
    bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
        for p, c in zip("abcdefg", "bcdefgh"))
    with pytest.raises(InputError) as info:
        parse_yaml(bomb, "f.yaml")
    assert "expands to more than" in str(info.value)
