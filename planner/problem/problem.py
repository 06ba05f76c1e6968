"""Problem files: a robot, a motion, the output settings and what is
uncertain, from YAML.

A problem file has up to four top-level keys: ``robot`` (see
:meth:`planner.Robot.from_dict`), ``motion`` (its ``type`` picks the schema
of :data:`planner.files.schema.MOTIONS`), ``output`` (optional) and
``uncertainty`` (optional, :class:`planner.simulate.robust.Uncertainty`).  Every
error names the file, the line, the key path and the value.
"""

from __future__ import annotations

import difflib
import hashlib
import math
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from ..files import schema
from ..files import bounds
from ..errors import InputError
from ..feasibility.trajectory import check_rate
from ..robot.hardware import ROW_RATES
from ..robot.robot import Robot
from ..robot.uncertainty import Uncertainty
from ..robot.workspace import in_static_workspace
from ..files.yamlio import decode, parse_yaml, read_file

_TOP_KEYS = ("robot", "motion", "output", "uncertainty")


@dataclass
class Problem:
    """A loaded problem.

    Attributes
    ----------
    robot : Robot
    motion : schema.PeriodicSpec | schema.PointToPointSpec | schema.PathSpec
    output : schema.OutputSpec
    path : str or None
        The file it came from.
    sha256 : str or None
        Hash of the file's bytes (recorded in the export sidecar).
    uncertainty : planner.simulate.robust.Uncertainty or None
        The ``uncertainty:`` block (what ``planner certify`` draws from);
        None when the file has none.
    """

    robot: Robot
    motion: schema.Spec
    output: schema.OutputSpec
    path: Optional[str] = None
    sha256: Optional[str] = None
    uncertainty: Optional[Uncertainty] = None


def problem_from_dict(data, name: str = "<dict>") -> Problem:
    """Build a :class:`Problem` from parsed data (keys as in a problem file).

    Beyond the schema, the work the file asks for is bounded here, before
    anything is planned (:func:`work_estimate`).
    """

    if not isinstance(data, dict):
        raise InputError((), "a problem file must be a mapping with keys "
                         "robot, motion and output", data)
    missing = [k for k in ("robot", "motion") if k not in data]
    for key in data:
        if key not in _TOP_KEYS:
            close = difflib.get_close_matches(str(key), _TOP_KEYS, n=1, cutoff=0.75)
            hint = f" (did you mean `{close[0]}`?)" if close else \
                f"; expected one of {', '.join(_TOP_KEYS)}"
            if missing:
                hint += "; and the required key" + ("s " if len(missing) > 1 else " ") \
                    + ", ".join(f"`{k}`" for k in missing) \
                    + (" are" if len(missing) > 1 else " is") + " missing"
            raise InputError((key,), f"unknown key `{key}`{hint}")
    if missing:
        raise InputError((missing[0],), "required key is missing")
    # Overflow and invalid-value warnings of the physics checks are not for
    # the user: the schema bounds every number, and a check that meets a
    # non-finite value refuses it with its key.
    with np.errstate(all="ignore"):
        robot = Robot.from_dict(data["robot"], ("robot",))
        motion = data["motion"]
        if not isinstance(motion, dict):
            raise InputError(("motion",), "must be a mapping with a 'type' key", motion)
        if "type" not in motion:
            _refuse_untyped(motion)
        kind = motion["type"]
        if not isinstance(kind, str) or kind not in schema.MOTIONS:
            what = "" if isinstance(kind, str) else \
                f", as one word (not {_describe_type(kind)})"
            close = difflib.get_close_matches(kind, list(schema.MOTIONS), n=1) \
                if isinstance(kind, str) else []
            raise InputError(("motion", "type"), "must be one of " + ", ".join(schema.MOTIONS)
                             + what + (f" (did you mean `{close[0]}`?)" if close else ""),
                             kind)
        spec = schema.validate(schema.MOTIONS[kind], motion, ("motion",))
        output = schema.validate(schema.OutputSpec,
                                 _with_row_rate(robot, spec, data.get("output")), ("output",))
        _validate_motion(robot, spec)
        _validate_work(robot, spec, output)
        block = data.get("uncertainty")
        uncertainty = None if block is None else Uncertainty(**schema.validate(
            schema.UncertaintySpec, block, ("uncertainty",)).model_dump())
        robot.uncertainty = uncertainty
    return Problem(robot, spec, output, name, uncertainty=uncertainty)


def _with_row_rate(robot: Robot, spec, output):
    """The ``output:`` block with the row rate of the robot's playback when
    it gives none (:data:`planner.robot.hardware.ROW_RATES`); a linear
    playback's lowered 1 kHz at a time, down to the cubic's, while the work
    budget (:func:`work_estimate`) refuses it."""
    output = {} if output is None else output
    if not isinstance(output, dict) or "rate" in output or robot.winch is None:
        return output
    rate, least = ROW_RATES[robot.winch.playback], ROW_RATES["cubic"]
    while rate > least:
        trial = schema.validate(schema.OutputSpec, {**output, "rate": rate}, ("output",))
        if work_estimate(robot, spec, trial)["load"] <= 1.0:
            break
        rate -= 1000.0
    return {**output, "rate": max(rate, least)}


def _refuse_untyped(motion: dict) -> None:
    """The error of a motion without ``type``: at a misspelt key beside it
    (none of the motions takes it), naming both, else at ``motion.type``."""
    known = sorted(set().union(*(spec.model_fields for spec in schema.MOTIONS.values())))
    kinds = ", ".join(schema.MOTIONS)
    for key in motion:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.75)
            hint = f" (did you mean `{close[0]}`?)" if close else \
                " (check its spelling in the problem-file reference)"
            raise InputError(("motion", key), f"unknown key `{key}`{hint}; and the required "
                             f"key `motion.type` ({kinds}) is missing")
    raise InputError(("motion", "type"), f"required key is missing: one of {kinds}")


def validate_problem(problem) -> None:
    """Check a :class:`Problem` as :func:`load_problem` checks a file, for
    one built or changed in code (:func:`planner.solve` calls it first): the
    motion and output keys against the schema (their bounds), the checks of
    the motion against the robot (targets off plane Pi, rest poses in the
    static workspace) and the work bound.

    Raises
    ------
    TypeError
        When ``problem`` is not a Problem, or its robot, motion or output is
        not of its type.
    InputError
        As :func:`load_problem` for the same keys in a file (at the file of
        ``problem.path``, if any).
    """

    if not isinstance(problem, Problem):
        raise TypeError(f"problem must be a planner.Problem (from planner.load_problem), got "
                        f"{type(problem).__name__}")
    for name, kinds in (("robot", (Robot,)), ("motion", tuple(schema.MOTIONS.values())),
                        ("output", (schema.OutputSpec,))):
        if not isinstance(getattr(problem, name), kinds):
            raise TypeError(f"problem.{name} must be a {' or '.join(k.__name__ for k in kinds)}, "
                            f"got {type(getattr(problem, name)).__name__}")
    try:
        with np.errstate(all="ignore"):
            # Fields set in code to a wrong type are the schema's to refuse,
            # without pydantic's serializer warnings on the way.
            motion: schema.Spec = problem.motion
            spec = schema.validate(type(motion), motion.model_dump(warnings=False), ("motion",))
            output = schema.validate(schema.OutputSpec, problem.output.model_dump(
                warnings=False), ("output",))
            _validate_motion(problem.robot, spec)
            _validate_work(problem.robot, spec, output)
    except InputError as err:
        raise err.located(problem.path if problem.path != "<dict>" else None) from None


def _describe_type(value) -> str:
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, bool):
        return "true/false"
    if value is None:
        return "empty"
    return "a number" if isinstance(value, (int, float)) else type(value).__name__


def _validate_motion(robot: Robot, spec) -> None:
    """Checks of a motion that need the robot or more than one key: rest
    poses inside the SEW, the keys of each periodic shape, waypoints that
    do not coincide, stop indices inside the waypoint list, targets off
    plane Pi (the planner cannot even evaluate a target on it)."""
    rests: list[tuple[Any, Optional[list]]]   # (key below motion, point)
    if isinstance(spec, schema.PeriodicSpec):
        _validate_periodic(spec)
        rests = [("center", spec.center)]
        if spec.transition is not None:
            rests += [(("transition", k), getattr(spec.transition, k))
                      for k in ("from_rest", "to_rest")]
    elif isinstance(spec, schema.PointToPointSpec):
        rests = [("start", spec.start), ("end", spec.end)]
        heights = robot.height_below_plane(np.asarray(spec.targets, dtype=float))
        for on_plane in np.flatnonzero(np.abs(heights) < 1e-9):
            k = int(on_plane)
            raise InputError(("motion", "targets", k), "lies on plane Pi through the "
                             "A*_ij (the actuation singularity, paper Sec. 5), where no "
                             "tension holds the platform: a target must lie below it by the "
                             "singularity margin", spec.targets[k])
    else:                                                   # PathSpec
        n = len(spec.waypoints)
        for i in range(1, n):
            if np.linalg.norm(np.subtract(spec.waypoints[i], spec.waypoints[i - 1])) < 1e-6:
                raise InputError(("motion", "waypoints", i), "coincides with the waypoint "
                                 "before it", spec.waypoints[i])
        for i, stop in enumerate(spec.stops):
            if stop >= n:
                raise InputError(("motion", "stops", i),
                                 f"no waypoint with this index (there are {n}, from 0)", stop)
        rests = [(("waypoints", 0), spec.waypoints[0]), (("waypoints", n - 1), spec.waypoints[-1])]
    for key, point in rests:
        if point is None:
            continue
        key = ("motion",) + (key if isinstance(key, tuple) else (key,))
        if not in_static_workspace(robot, np.asarray(point, dtype=float),
                                   robot.limits.tension[0])[0]:
            raise InputError(key, "the platform rests here, so it must lie inside the static "
                             "workspace with every tension >= the minimum", point)


def _validate_periodic(spec) -> None:
    """The keys each periodic shape needs, and those it does not take."""
    key = ("motion",)
    if spec.shape in ("ellipse", "figure-eight", "rounded-square") and spec.u is None:
        raise InputError(key + ("u",), f"required for shape {spec.shape}")
    if spec.shape == "points" and spec.points is None:
        raise InputError(key + ("points",), "required for shape points")
    if spec.shape != "points" and (spec.points is not None or spec.phases is not None):
        raise InputError(key + ("points" if spec.points is not None else "phases",),
                         "only for shape points")
    if spec.shape == "ellipse":
        if spec.period is not None:
            raise InputError(key + ("period",), "an ellipse takes a frequency (or natural), "
                             "not a period", spec.period)
    else:
        if spec.period is None:
            raise InputError(key + ("period",), f"required for shape {spec.shape}: a period in "
                             "s, or [min, max] to let the optimiser choose")
        if spec.frequency != "natural":
            raise InputError(key + ("frequency",), "only for shape ellipse; give a period",
                             spec.frequency)
        if isinstance(spec.period, list) and not spec.period[0] < spec.period[1]:
            raise InputError(key + ("period",), "must be [min, max] with min < max", spec.period)
    if spec.phases is not None:
        if len(spec.phases) != len(spec.points):
            raise InputError(key + ("phases",), "needs one phase per point", spec.phases)
        if any(b <= a for a, b in zip(spec.phases, spec.phases[1:])):
            raise InputError(key + ("phases",), "must increase", spec.phases)


def _rest_move_seconds(a, b, gravity: float) -> float:
    """Upper estimate of a jerk-limited rest-to-rest move from ``a`` to ``b``
    (:func:`planner.motions.transitions.verified_rest_move` at its second
    try: 0.25 m/s, g / 8, 1.25 g per s): d / v + v / a + a / j."""
    d = math.dist(a, b)
    if d < 1e-9:
        return 0.0
    v, acc, jerk = 0.25, gravity / 8, 1.25 * gravity
    return d / v + v / acc + acc / jerk


def _half_swing(robot, a, b) -> float:
    """Half a period of the pendulum hinged on plane Pi above the middle of a
    and b, s (:func:`planner.motions.point_to_point.half_swing_time`)."""
    mid = 0.5 * (np.asarray(a, float) + np.asarray(b, float))
    depth = max(float(robot.height_below_plane(mid)[0]), 1e-3)
    return math.pi * math.sqrt(depth / robot.gravity)


def _winch_seconds(robot, a, b) -> float:
    """Least time a move from ``a`` to ``b`` takes at the winch speed limit, s
    (the largest change of a cable length over the cable speed limit)."""
    winch = robot.winch
    if winch is None or winch.max_speed is None:
        return 0.0
    speed = winch.max_speed * winch.effective_radius / winch.gear_ratio
    rho = robot.cable_lengths(np.array([a, b], dtype=float))
    return float(np.max(np.abs(rho[1] - rho[0]))) / speed


def highest_mode_bound(robot) -> float:
    """An upper bound of the highest frequency of the platform on its elastic
    cables at home, rad/s: omega_max^2 <= trace(M^-1/2 K M^-1/2) <= sum_i
    (EA_i / L_i) (1 / m + |b_i - c|^2 / I_min), L_i the cable lengths at
    home, b_i - c the attachment points from the real centre of mass, I_min
    the smallest principal inertia."""
    bound = sum(_mode_terms(robot))
    return math.sqrt(bound) if math.isfinite(bound) and bound >= 0 else math.inf


def _mode_terms(robot) -> tuple:
    """The translational and rotational terms of :func:`highest_mode_bound`'s
    sum, rad^2/s^2."""
    ea = np.asarray(robot.elasticity.stiffness, dtype=float)
    length = robot.cable_lengths(np.asarray(robot.home, float)[None])[0]
    arm = np.sum((robot.platform - robot.com_offset) ** 2, axis=1)
    i_min = float(np.min(np.linalg.eigvalsh(robot.inertia)))
    with np.errstate(all="ignore"):
        return (float(np.sum(ea / length / robot.mass)),
                float(np.sum(ea / length * arm / i_min)))


def work_estimate(robot, spec, output, rate: float | None = None) -> dict:
    """The duration of a motion and the samples its plan holds, estimated
    from the problem file alone (nothing is planned), and the limit.

    * periodic: (cycles + 2 x :data:`~planner.files.bounds.SWING_CYCLES_ESTIMATE`)
      periods (an ellipse's period from its frequency, ``natural`` from the
      depth of the centre below plane Pi; an optimised shape's from its
      ``period``, the largest of a range), plus the rest moves of
      ``transition``;
    * point-to-point: per leg, :data:`~planner.files.bounds.HALF_SWINGS_ESTIMATE`
      half-swings of the pendulum hinged on Pi above it, or the time the winch
      speed limit needs for it if longer (at most
      :data:`~planner.files.bounds.MAX_LEG_SECONDS`);
    * path: the same per run between stops, and one half-swing per other
      waypoint;

    plus the lead-in moves of ``output.lead_in``.  Samples are the duration
    times (rate + verification rate, at least
    :data:`~planner.files.bounds.VERIFY_RATE`) times the motion's
    :data:`~planner.files.bounds.WORK_FACTOR`; the elastic simulation's steps
    the duration times rate x substeps, enough substeps that
    :func:`highest_mode_bound` x step <= 0.5.

    The plan is refused when ``load`` = samples /
    :data:`~planner.files.bounds.MAX_SAMPLES` + steps /
    :data:`~planner.files.bounds.MAX_SIMULATION_STEPS` exceeds 1 (the two share the
    memory).

    Returns
    -------
    dict
        ``duration`` (s), ``samples``, ``limit`` (the largest samples
        allowed), ``steps`` (of the simulation), ``steps_limit``, ``load``,
        ``key`` (the key that sets the length of the motion), ``period`` (s,
        periodic motions).
    """
    rate = float(output.rate if rate is None else rate)
    fine = check_rate(rate)
    period = None
    if isinstance(spec, schema.PeriodicSpec):
        key = ("motion", "cycles")
        duration, period, first, last = _periodic_seconds(robot, spec)
    else:
        duration, first, last, key = _stopping_seconds(robot, spec)
    if output.lead_in:
        duration += _rest_move_seconds(robot.home, first, robot.gravity) \
            + _rest_move_seconds(last, robot.home, robot.gravity)
    omega = highest_mode_bound(robot)
    substeps = max(1, math.ceil(omega / rate / bounds.SIMULATION_STEP_FACTOR - 1e-9)) \
        if math.isfinite(omega) else math.inf
    kind = ("ellipse" if spec.shape == "ellipse" else "optimised shape") \
        if isinstance(spec, schema.PeriodicSpec) else spec.type
    samples = duration * (rate + fine) * bounds.WORK_FACTOR[kind]
    steps = duration * rate * substeps
    return {"duration": duration, "samples": samples, "steps": steps,
            "load": samples / bounds.MAX_SAMPLES + steps / bounds.MAX_SIMULATION_STEPS,
            "limit": bounds.MAX_SAMPLES,
            "steps_limit": bounds.MAX_SIMULATION_STEPS,
            "period": period, "key": key}


def _periodic_seconds(robot, spec) -> tuple:
    """A periodic motion's estimated duration (s), its period (s) and its
    first and last points (:func:`work_estimate`)."""
    if spec.shape == "ellipse":
        if spec.frequency == "natural":
            depth = float(robot.height_below_plane(np.asarray(spec.center, float))[0])
            period = 2 * math.pi * math.sqrt(depth / robot.gravity) if depth > 0 else 0.0
        else:
            period = 2 * math.pi / float(spec.frequency)
    else:
        period = float(max(spec.period) if isinstance(spec.period, list) else spec.period)
    duration = (spec.cycles + 2 * bounds.SWING_CYCLES_ESTIMATE) * period
    first = last = spec.center
    if spec.transition is not None:
        for point in (spec.transition.from_rest, spec.transition.to_rest):
            if point is not None:
                duration += _rest_move_seconds(point, spec.center, robot.gravity)
        first = spec.transition.from_rest or spec.center
        last = spec.transition.to_rest or spec.center
    return duration, period, first, last


def _stopping_seconds(robot, spec) -> tuple:
    """A point-to-point motion's or a path's estimated duration (s), its
    first and last points and the key that sets its length
    (:func:`work_estimate`)."""
    if isinstance(spec, schema.PointToPointSpec):
        stops = [spec.start, *spec.targets, spec.end or spec.start]
        passes, key = [], ("motion", "targets")
    else:
        ends = sorted({0, len(spec.waypoints) - 1, *spec.stops})
        stops = [spec.waypoints[i] for i in ends]
        passes = [spec.waypoints[i] for i in range(len(spec.waypoints)) if i not in ends]
        key = ("motion", "waypoints")
    duration = 0.0
    for a, b in zip(stops, stops[1:]):
        swing = bounds.HALF_SWINGS_ESTIMATE * _half_swing(robot, a, b)
        duration += min(bounds.MAX_LEG_SECONDS, max(swing, _winch_seconds(robot, a, b)))
    duration += sum(_half_swing(robot, p, p) for p in passes)
    return duration, stops[0], stops[-1], key


def _validate_work(robot, spec, output) -> None:
    """Refuse a motion whose plan and simulation would pass the work budget
    (:func:`work_estimate`), naming the key to change."""
    work = work_estimate(robot, spec, output)
    if work["load"] <= 1.0:
        return
    budget = (f"{work['load']:.3g} times the budget ({work['limit']:.3g} samples or "
              f"{work['steps_limit']:.3g} steps, for a peak memory of 1 GB)")
    if work["steps"] / work["steps_limit"] > work["samples"] / work["limit"]:
        ea = [float(x) for x in robot.elasticity.stiffness]
        key: tuple[str, ...] = ("robot", "elasticity", "stiffness")
        value = ea[0] if len(set(ea)) == 1 else ea
        trans, rot = _mode_terms(robot)
        if not rot <= 10 * trans:      # an unusually small inertia sets the highest mode
            key, value = ("robot", "inertia"), robot.inertia.tolist()
        raise InputError(key, "too much work: the elastic simulation needs "
                         f"{work['steps'] / work['duration']:.3g} steps per s (the cables' "
                         f"highest mode is below {highest_mode_bound(robot):.3g} rad/s) over "
                         f"about {work['duration']:.4g} s of motion (estimated from the "
                         f"file): {budget}; a lower stiffness, a larger mass or inertia, or a "
                         "shorter motion", value)
    key = work["key"]
    slowest = work_estimate(robot, spec, output, rate=10.0)         # the lowest rate
    if slowest["load"] <= 1.0:
        key = ("output", "rate")
    elif isinstance(spec, schema.PeriodicSpec) and \
            slowest["load"] * (1 + 2 * bounds.SWING_CYCLES_ESTIMATE) \
            / (spec.cycles + 2 * bounds.SWING_CYCLES_ESTIMATE) > 1.0:
        key = ("motion", "frequency" if spec.shape == "ellipse" else "period")
    value = output.rate if key[0] == "output" else getattr(spec, key[1])
    value = len(value) if key[1] in ("targets", "waypoints") else value
    advice = {"rate": "a lower output.rate",
              "cycles": "fewer cycles or a lower output.rate",
              "frequency": "a faster motion",
              "period": "a shorter period",
              "targets": "fewer targets or a lower output.rate",
              "waypoints": "fewer waypoints or stops, or a lower output.rate"}[key[1]]
    raise InputError(key, f"too much work: the motion lasts about {work['duration']:.4g} s "
                     f"(estimated from the file), so its plan at {output.rate:g} Hz holds "
                     f"{work['samples']:.3g} samples and its elastic simulation "
                     f"{work['steps']:.3g} steps: {budget}; {advice}", value)


def load_problem(path) -> Problem:
    """Load and validate a problem file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Problem

    Raises
    ------
    InputError
        One line naming the file, line, key path and value of the first
        problem found.
    """
    name = str(path)
    raw = read_file(path)
    text = decode(raw, name)
    doc = parse_yaml(text, name)
    try:
        problem = problem_from_dict(doc.data, name)
    except InputError as err:
        raise doc.locate(err) from None
    problem.sha256 = hashlib.sha256(raw).hexdigest()
    return problem
