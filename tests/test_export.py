"""The winch-angle exporter: CSV columns and sidecar, refusal and atomicity,
forward kinematics."""

import json
import os

import numpy as np
import pytest

from planner.robot import elastic
from planner.robot.elastic import home_command, pair_mean
from planner import InputError, Limits, Robot, Trajectory, Winch, triangle_hexagon_layout
from planner.files import atomic
from planner.export import export
from planner import InfeasibleError
from planner.export.export import (ALL_COLUMNS, COLUMNS, MOTOR_COLUMNS, UNITS, export_csv,
                                   forward_kinematics, read_csv, winch_columns)
from planner.robot.workspace import in_static_workspace

EXPECTED_COLUMNS = ("t,x,y,z,vx,vy,vz,ax,ay,az,rho_12,rho_34,rho_56,theta_12,theta_34,theta_56,"
                    "omega_12,omega_34,omega_56,tau_1,tau_2,tau_3,tau_4,tau_5,tau_6").split(",")


# ------------------------------------------------------------------ helpers
def make_robot(winch=None, **kw):
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    return Robot(frame, platform, mass=2.0, limits=kw.pop("limits", Limits(tension=(0.5, 200.0))),
                 winch=Winch(0.05, gear_ratio=10) if winch is None else winch, **kw)


def smoothstep7(x):
    """s, s', s'', s''' of the 7th-order smoothstep (zero 1st-3rd derivatives at 0, 1)."""
    s = 35 * x**4 - 84 * x**5 + 70 * x**6 - 20 * x**7
    ds = 140 * x**3 - 420 * x**4 + 420 * x**5 - 140 * x**6
    dds = 420 * x**2 - 1680 * x**3 + 2100 * x**4 - 840 * x**5
    ddds = 840 * x - 5040 * x**2 + 8400 * x**3 - 4200 * x**4
    return s, ds, dds, ddds


def rest_to_rest(p0, p1, duration):
    """p(t) = p0 + (p1 - p0) s(t / T): at rest (v = a = j = 0) at both ends."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0

    def func(t):
        s, ds, dds, ddds = smoothstep7(t / duration)
        return (p0 + np.outer(s, d), np.outer(ds / duration, d),
                np.outer(dds / duration**2, d), np.outer(ddds / duration**3, d))

    return Trajectory(duration, func)


def small_move(robot, duration=1.5):
    return rest_to_rest(robot.home, robot.home + [0.05, 0.03, -0.1], duration)


@pytest.fixture
def robot():
    return make_robot()


# ------------------------------------------------------------------ columns
def test_winch_columns_names_and_shapes(robot):
    s = small_move(robot).sample(200.0)
    cols = winch_columns(robot, s)
    assert list(cols) == list(COLUMNS[10:] + MOTOR_COLUMNS)
    for v in cols.values():
        assert v.shape == (len(s),)
    rho = np.linalg.norm(robot.astar[None] - s.p[:, None], axis=2)
    np.testing.assert_allclose(np.column_stack([cols["rho_12"], cols["rho_34"], cols["rho_56"]]),
                               rho, rtol=0, atol=1e-15)
    tau = robot.cable_tensions(s.p, s.a)
    np.testing.assert_allclose(np.column_stack([cols[f"tau_{i}"] for i in range(1, 7)]), tau)


def test_no_winch_is_input_error(tmp_path):
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    r = Robot(frame, platform, mass=2.0)
    traj = small_move(r)
    with pytest.raises(InputError) as err:
        export_csv(r, traj, tmp_path / "a.csv")
    assert err.value.key == ("robot", "winch")
    with pytest.raises(InputError):
        winch_columns(r, traj.sample(10.0))
    assert not list(tmp_path.iterdir())


def test_csv_header_order_and_rows_at_k_over_rate(robot, tmp_path):
    path = tmp_path / "traj.csv"
    traj = small_move(robot, duration=1.2345)
    for rate in (1000.0, 250.0, 333.0):
        report = export_csv(robot, traj, path, rate=rate)
        assert report.feasible
        header = path.read_text().splitlines()[0].split(",")
        assert header[:25] == EXPECTED_COLUMNS
        assert header == list(ALL_COLUMNS)
        data = read_csv(path)
        n = int(np.ceil(traj.duration * rate - 1e-9)) + 1
        assert len(data["t"]) == n
        k = np.arange(n)
        assert np.array_equal(data["t"], k / rate)       # bit for bit
        assert data["t"][0] == 0.0 and data["t"][-1] >= traj.duration


def test_csv_values_have_at_least_nine_digits(robot, tmp_path):
    path = tmp_path / "traj.csv"
    traj = small_move(robot)
    export_csv(robot, traj, path, rate=100.0)
    data = read_csv(path)
    s = traj.sample(100.0)
    expect = export.csv_columns(robot, s)
    for name in ALL_COLUMNS:
        np.testing.assert_allclose(data[name], expect[name], rtol=1e-9, atol=1e-12, err_msg=name)


def test_theta_zero_at_home_and_sign(robot):
    s = small_move(robot).sample(100.0)
    assert np.allclose(s.p[0], robot.home)
    cols = winch_columns(robot, s)
    for k in ("12", "34", "56"):
        assert abs(cols[f"theta_{k}"][0]) < 1e-13
        assert abs(cols[f"motor_angle_{k}"][0]) < 1e-12
        # Positive when the cable pays out; the geometric length less the
        # fed-forward stretch, which is below 1e-4 of the length here.
        rho = cols[f"rho_{k}"]
        np.testing.assert_allclose(cols[f"theta_{k}"], (rho - rho[0]) / 0.05,
                                   atol=1e-4 * rho.max() / 0.05)
    # The move goes down: every cable pays out.
    assert all(cols[f"theta_{k}"][-1] > 0 for k in ("12", "34", "56"))


def test_home_elsewhere_shifts_theta_zero():
    home = [0.05, -0.02, -0.5]
    r = make_robot(home=home)
    s = rest_to_rest(home, [0.0, 0.0, -0.4], 1.0).sample(50.0)
    cols = winch_columns(r, s)
    assert max(abs(cols[f"theta_{k}"][0]) for k in ("12", "34", "56")) < 1e-13
    assert max(abs(cols[f"theta_{k}"][-1]) for k in ("12", "34", "56")) > 1e-3


@pytest.mark.parametrize("winch", [Winch(0.05, gear_ratio=10),
                                   Winch(0.03, pitch=0.05, gear_ratio=3)],
                         ids=["plain", "helical"])
def test_omega_matches_finite_difference_of_theta(winch):
    robot = make_robot(winch=winch)
    rate = 2000.0
    s = small_move(robot, duration=0.8).sample(rate)
    cols = winch_columns(robot, s)
    h = 1.0 / rate
    for k in ("12", "34", "56"):
        th, om = cols[f"theta_{k}"], cols[f"omega_{k}"]
        fd = (th[2:] - th[:-2]) / (2 * h)
        scale = np.abs(om).max()
        assert scale > 0.1
        np.testing.assert_allclose(fd, om[1:-1], atol=1e-5 * scale)
        # and the motor acceleration against a finite difference of the motor speed
        ms, ma = cols[f"motor_speed_{k}"], cols[f"motor_acceleration_{k}"]
        fd_a = (ms[2:] - ms[:-2]) / (2 * h)
        np.testing.assert_allclose(fd_a, ma[1:-1], atol=1e-4 * np.abs(ma).max())


def test_motor_columns_are_gear_ratio_times_drum():
    for ratio in (1.0, 10.0, 37.5):
        r = make_robot(winch=Winch(0.04, pitch=0.01, gear_ratio=ratio))
        s = small_move(r).sample(100.0)
        cols = winch_columns(r, s)
        for k in ("12", "34", "56"):
            np.testing.assert_allclose(cols[f"motor_angle_{k}"], ratio * cols[f"theta_{k}"],
                                       rtol=1e-15, atol=0)
            np.testing.assert_allclose(cols[f"motor_speed_{k}"], ratio * cols[f"omega_{k}"],
                                       rtol=1e-15, atol=0)
        # motor acceleration = ratio * rho'' / r_eff, rho'' independent of the winch
        r1 = make_robot(winch=Winch(0.04, pitch=0.01, gear_ratio=1.0))
        base = winch_columns(r1, s)
        for k in ("12", "34", "56"):
            np.testing.assert_allclose(cols[f"motor_acceleration_{k}"],
                                       ratio * base[f"motor_acceleration_{k}"], rtol=1e-13,
                                       atol=1e-14)


def test_helical_pitch_effective_radius():
    r_drum, pitch = 0.05, 0.02
    plain = make_robot(winch=Winch(r_drum))
    helix = make_robot(winch=Winch(r_drum, pitch=pitch))
    r_eff = np.sqrt(r_drum**2 + (pitch / (2 * np.pi))**2)
    assert helix.winch.effective_radius == pytest.approx(r_eff, rel=1e-15)
    s = small_move(plain).sample(100.0)
    a, b = winch_columns(plain, s), winch_columns(helix, s)
    for k in ("12", "34", "56"):
        # The same commanded length, whatever the groove.
        np.testing.assert_allclose(b[f"theta_{k}"] * r_eff, a[f"theta_{k}"] * r_drum, atol=1e-14)
        np.testing.assert_allclose(b[f"theta_{k}"][1:] / a[f"theta_{k}"][1:], r_drum / r_eff,
                                   rtol=1e-10)
        np.testing.assert_allclose(b[f"omega_{k}"] * r_eff, a[f"omega_{k}"] * r_drum, atol=1e-14)


# ------------------------------------------------------------------ export
def test_sidecar_contents(robot, tmp_path):
    path = tmp_path / "traj.csv"
    problem = tmp_path / "problem.yaml"
    problem.write_text("robot: {}\n")
    report = export_csv(robot, small_move(robot), path, rate=500.0, source=problem)
    side = json.loads((tmp_path / "traj.csv.json").read_text())
    import planner
    assert side["planner_version"] == planner.__version__
    assert side["rate"] == 500.0
    assert side["feasible"] is True and side["forced"] is False
    assert side["problem_hash"].startswith("sha256:")
    assert side["source"] == str(problem)
    assert side["columns"] == list(ALL_COLUMNS)
    assert set(side["units"]) == set(ALL_COLUMNS)
    assert side["units"]["theta_12"] == "rad" and side["units"]["tau_6"] == "N"
    assert side["units"]["omega_34"] == "rad/s" and side["units"]["ax"] == "m/s^2"
    assert side["units"]["motor_acceleration_56"] == "rad/s^2"
    assert side["robot"] == json.loads(json.dumps(robot.to_dict()))
    assert side["verification"] == json.loads(json.dumps(report.to_dict()))
    assert side["samples"] == len(read_csv(path)["t"])
    # An explicit hash wins; non-finite limits become null (strict JSON).
    r2 = make_robot(limits=Limits())
    export_csv(r2, small_move(r2), path, problem_hash="abc123", source=problem)
    text = (tmp_path / "traj.csv.json").read_text()
    assert "Infinity" not in text and "NaN" not in text
    side = json.loads(text)
    assert side["problem_hash"] == "abc123"
    assert side["robot"]["limits"]["tension"] == [0.0, None]
    assert sorted(os.listdir(tmp_path)) == ["problem.yaml", "traj.csv", "traj.csv.json"]


def fast_drop(robot):
    """Down 0.3 m in 0.2 s: peak downward acceleration well above g, slack cables."""
    return rest_to_rest(robot.home, robot.home + [0.0, 0.0, -0.3], 0.2)


def test_refuses_infeasible_and_force_marks_sidecar(robot, tmp_path):
    path = tmp_path / "bad.csv"
    with pytest.raises(InfeasibleError) as err:
        export_csv(robot, fast_drop(robot), path)
    assert not err.value.report.feasible
    assert "tension" in str(err.value)
    assert not isinstance(err.value, ValueError)
    assert list(tmp_path.iterdir()) == []

    report = export_csv(robot, fast_drop(robot), path, force=True)
    assert not report.feasible
    side = json.loads((tmp_path / "bad.csv.json").read_text())
    assert side["feasible"] is False and side["forced"] is True
    assert side["verification"]["feasible"] is False
    assert len(read_csv(path)["t"]) == 201


def test_winch_limit_violation_is_infeasible(tmp_path):
    r = make_robot(winch=Winch(0.05, gear_ratio=10, max_speed=1.0))
    with pytest.raises(InfeasibleError) as err:
        export_csv(r, small_move(r, duration=0.5), tmp_path / "w.csv")
    assert err.value.report["winch_speed"].margin < 0
    assert list(tmp_path.iterdir()) == []


def test_must_start_and_end_at_rest(robot, tmp_path):
    p0 = robot.home
    d = np.array([0.05, 0.0, 0.0])
    moving = Trajectory(1.0, lambda t: (p0 + np.outer(t, d), np.tile(d, (len(t), 1)),
                                        np.zeros((len(t), 3)), np.zeros((len(t), 3))))
    with pytest.raises(ValueError, match="at rest"):
        export_csv(robot, moving, tmp_path / "m.csv", force=True)
    # At rest in velocity but still accelerating at the end.
    accel = Trajectory(1.0, lambda t: (p0 + 0.05 * np.outer(t**3, d), 0.15 * np.outer(t**2, d),
                                       0.3 * np.outer(t, d), 0.3 * np.outer(np.ones_like(t), d)))
    with pytest.raises(ValueError, match="ends moving"):
        export_csv(robot, accel, tmp_path / "m.csv")
    assert list(tmp_path.iterdir()) == []


def test_must_rest_inside_static_workspace(robot, tmp_path):
    outside = np.array([0.8, 0.0, -0.5])
    assert not in_static_workspace(robot, outside)[0]
    traj = rest_to_rest(robot.home, outside, 3.0)
    with pytest.raises(ValueError, match="static workspace"):
        export_csv(robot, traj, tmp_path / "o.csv", force=True)
    assert list(tmp_path.iterdir()) == []


def test_bad_rate(robot, tmp_path):
    for rate in (0.0, -5.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="rate"):
            export_csv(robot, small_move(robot), tmp_path / "r.csv", rate=rate)


# ------------------------------------------------------------------ atomicity
@pytest.mark.parametrize("exc", [OSError("disk full"), KeyboardInterrupt()])
def test_failed_write_leaves_no_partial_file(robot, tmp_path, monkeypatch, exc):
    path = tmp_path / "traj.csv"
    calls = []
    real = export._write_chunk

    def failing(fh, rows):
        calls.append(len(rows))
        if len(calls) == 2:
            raise exc
        real(fh, rows)

    monkeypatch.setattr(export, "WRITE_CHUNK", 100)
    monkeypatch.setattr(export, "_write_chunk", failing)
    with pytest.raises(type(exc)):
        export_csv(robot, small_move(robot), path, rate=1000.0)
    assert len(calls) == 2
    assert list(tmp_path.iterdir()) == []

    # With earlier files in place, a failed export leaves them intact.
    monkeypatch.setattr(export, "_write_chunk", real)
    export_csv(robot, small_move(robot), path, rate=100.0)
    before = path.read_bytes(), (tmp_path / "traj.csv.json").read_bytes()
    calls.clear()
    monkeypatch.setattr(export, "_write_chunk", failing)
    with pytest.raises(type(exc)):
        export_csv(robot, small_move(robot, duration=1.0), path, rate=1000.0)
    assert (path.read_bytes(), (tmp_path / "traj.csv.json").read_bytes()) == before
    assert sorted(os.listdir(tmp_path)) == ["traj.csv", "traj.csv.json"]


def test_failed_sidecar_write_leaves_neither_file(robot, tmp_path, monkeypatch):
    path = tmp_path / "traj.csv"
    real = atomic._open_temp

    def opener(target, *args):
        fh, tmp = real(target, *args)
        if str(target).endswith(".json"):
            def broken(text):
                fh.__class__.write(fh, text[:10])
                raise KeyboardInterrupt
            fh.write = broken
        return fh, tmp

    monkeypatch.setattr(atomic, "_open_temp", opener)
    with pytest.raises(KeyboardInterrupt):
        export_csv(robot, small_move(robot), path, rate=100.0)
    assert list(tmp_path.iterdir()) == []


def test_failed_replace_cleans_up(robot, tmp_path, monkeypatch):
    path = tmp_path / "traj.csv"

    def no_replace(src, dst):
        raise PermissionError("read-only target")

    monkeypatch.setattr(atomic.os, "replace", no_replace)
    with pytest.raises(PermissionError):
        export_csv(robot, small_move(robot), path, rate=100.0)
    assert list(tmp_path.iterdir()) == []


def test_written_file_is_readable_by_others(robot, tmp_path):
    path = tmp_path / "traj.csv"
    export_csv(robot, small_move(robot), path, rate=50.0)
    umask = os.umask(0)
    os.umask(umask)
    assert (path.stat().st_mode & 0o777) == 0o666 & ~umask


# ------------------------------------------------------------------ read_csv
def test_read_csv_errors(tmp_path):
    good = ",".join(EXPECTED_COLUMNS)
    row = ",".join(["0"] * len(EXPECTED_COLUMNS))
    f = tmp_path / "x.csv"
    f.write_text("")
    with pytest.raises(ValueError, match="empty"):
        read_csv(f)
    f.write_text(good + "\n")
    with pytest.raises(ValueError, match="no data rows"):
        read_csv(f)
    f.write_text(good.replace(",tau_6", "") + "\n" + row[:-2] + "\n")
    with pytest.raises(ValueError, match="missing column.*tau_6"):
        read_csv(f)
    f.write_text(good + "\n" + row + "\n" + row.replace("0", "abc", 1) + "\n")
    with pytest.raises(ValueError, match=r"x.csv:3: column t: non-numeric value 'abc'"):
        read_csv(f)
    f.write_text(good + "\n" + row + ",0\n")
    with pytest.raises(ValueError, match="x.csv:2: 26 fields, the header has 25"):
        read_csv(f)
    f.write_text(good + "\n" + ",".join(["0", "nan"] + ["0"] * 23) + "\n")
    with pytest.raises(ValueError, match="column x: non-finite"):
        read_csv(f)
    f.write_text(good + ",t\n" + row + ",0\n")
    with pytest.raises(ValueError, match="repeated"):
        read_csv(f)
    f.write_text(good + ",extra\n" + row + ",7\n")
    data = read_csv(f)
    assert list(data) == EXPECTED_COLUMNS + ["extra"] and data["extra"][0] == 7.0


# ------------------------------------------------------------------ forward kinematics
def below_plane(robot, n, rng, depth=(0.05, 2.0), spread=1.5):
    pts = robot.plane_point + rng.uniform(-spread, spread, (n, 3))
    h = robot.height_below_plane(pts)
    want = rng.uniform(*depth, n)
    return pts + ((h - want) / robot.plane_normal[2])[:, None] * np.array([0.0, 0.0, 1.0])


def general_layout(seed, tilt=0.0, reverse=False):
    """a_i = a*_k + b_i with random b_i; A* from Sec. 7, optionally tilted about x."""
    rng = np.random.default_rng(seed)
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    astar = frame[0::2] - platform[0::2]
    if reverse:
        astar = astar[::-1]
    c, s = np.cos(tilt), np.sin(tilt)
    astar = astar @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]]).T + [0.3, -0.2, 1.0]
    b = rng.uniform(-0.25, 0.25, (6, 3))
    return Robot(astar[np.arange(6) // 2] + b, b, 3.0)


@pytest.mark.parametrize("make", [
    lambda: make_robot(),
    lambda: general_layout(1),
    lambda: general_layout(2, tilt=0.4),
    lambda: general_layout(3, tilt=-0.6, reverse=True),
], ids=["special", "general", "tilted", "tilted_reversed"])
def test_forward_kinematics_round_trip(make):
    robot = make()
    rng = np.random.default_rng(7)
    p = below_plane(robot, 2000, rng)
    assert np.all(robot.height_below_plane(p) > 0.04)
    # from the pair lengths |a* - p| ...
    rho = np.linalg.norm(robot.astar[None] - p[:, None], axis=2)
    np.testing.assert_allclose(forward_kinematics(robot, rho), p, rtol=0, atol=1e-9)
    # ... and from the six cable lengths
    np.testing.assert_allclose(forward_kinematics(robot, robot.cable_lengths(p)), p,
                               rtol=0, atol=1e-9)
    # one sample
    np.testing.assert_allclose(forward_kinematics(robot, rho[0]), p[:1], atol=1e-9)


def test_forward_kinematics_tilted_frame_is_really_tilted():
    robot = general_layout(2, tilt=0.4)
    assert np.ptp(robot.astar[:, 2]) > 0.1
    assert abs(robot.plane_normal[2]) < 0.99


def test_forward_kinematics_flags_spheres_that_do_not_meet(robot):
    rho = np.linalg.norm(robot.astar - robot.home, axis=1)
    bad = np.array([rho, [0.01, 0.01, 0.01], [rho[0], rho[1], rho[2] + 1.5],
                    [np.nan, 1.0, 1.0]])
    p = forward_kinematics(robot, bad)
    np.testing.assert_allclose(p[0], robot.home, atol=1e-12)
    assert np.all(np.isnan(p[1:]))
    # On plane Pi (z = 0): the touching root is kept.
    on = robot.plane_point
    p_on = forward_kinematics(robot, np.linalg.norm(robot.astar - on, axis=1))
    np.testing.assert_allclose(p_on[0], on, atol=1e-6)
    with pytest.raises(ValueError, match="shape"):
        forward_kinematics(robot, np.ones((4, 5)))


def test_forward_kinematics_round_trip_through_csv(robot, tmp_path):
    path = tmp_path / "traj.csv"
    traj = small_move(robot)
    export_csv(robot, traj, path, rate=200.0)
    data = read_csv(path)
    rho = np.column_stack([data["rho_12"], data["rho_34"], data["rho_56"]])
    p = np.column_stack([data["x"], data["y"], data["z"]])
    np.testing.assert_allclose(forward_kinematics(robot, rho), p, atol=1e-9)
    # and from the drum angles back to lengths: the commanded lengths plus the
    # pair's mean stretch at the CSV's tensions (damping term: at rest at the
    # ends, and below 1e-7 m in between).
    theta = np.column_stack([data["theta_12"], data["theta_34"], data["theta_56"]])
    tau = np.column_stack([data[f"tau_{i}"] for i in range(1, 7)])
    stretch = pair_mean(elastic.stretch(robot, rho, tau))
    lengths = home_command(robot) + theta * 0.05 + stretch
    np.testing.assert_allclose(forward_kinematics(robot, lengths), p, atol=2e-7)
    np.testing.assert_allclose(forward_kinematics(robot, lengths[[0, -1]]), p[[0, -1]],
                               atol=1e-9)


def test_units_cover_every_column():
    assert set(UNITS) == set(ALL_COLUMNS)
    assert list(COLUMNS) == EXPECTED_COLUMNS
