"""Typed schema of the robot part of a problem file (pydantic models).

The schema rejects unknown keys, wrong types (a string where a number is
due, a boolean for a number), non-finite numbers and out-of-range values.
The physics checks that need the whole geometry (parallelograms, collinear
A*, architectural singularity) live in :mod:`planner.robot.robot`.

The schema is pydantic's because pydantic is maintained, gives every
error with its key path (``loc``), and keeps the schema next to the types.
"""

from __future__ import annotations

import difflib
from typing import Annotated, Literal, Optional, TypeVar, Union

from pydantic import (AfterValidator, BaseModel, ConfigDict, Discriminator, Field, Tag,
                      ValidationError, field_validator, model_validator)

from ..errors import InputError, describe_char, format_key

from .bounds import (  # noqa: F401 (read as schema.NAME too)
    MAX_LENGTH, MIN_DRUM_RADIUS, MIN_MASS, MAX_MASS, MIN_GRAVITY, MAX_GRAVITY, MAX_TENSION,
    MAX_STIFFNESS, MAX_DAMPING, MAX_DAMPING_RATIO, MAX_WINCH_LAG, MIN_GEAR_RATIO,
    MAX_GEAR_RATIO, MAX_JOINT_NAME, MAX_MOTOR_SPEED, MAX_MOTOR_ACCELERATION, MAX_MOTOR_JERK,
    MAX_FREQUENCY,
    MAX_PERIOD, MAX_TARGETS, MAX_WAYPOINTS, MAX_POINTS, MIN_TRANSCRIPTION_NODES,
    MAX_TRANSCRIPTION_NODES, MAX_CYCLES, VERIFY_RATE, MAX_SAMPLES, WORK_FACTOR,
    MAX_SIMULATION_STEPS, MAX_SIMULATION_ROWS, SIMULATION_STEP_FACTOR, SWING_CYCLES_ESTIMATE,
    HALF_SWINGS_ESTIMATE, MAX_LEG_SECONDS)

Coordinate = Annotated[float, Field(ge=-MAX_LENGTH, le=MAX_LENGTH)]
Vec3 = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]
Length = Annotated[float, Field(ge=0, le=MAX_LENGTH)]
Range = Annotated[list[Length], Field(min_length=2, max_length=2)]
#: [min, max] whose max may be null: no upper limit.
OpenRange = Annotated[list[Optional[Annotated[float, Field(le=MAX_TENSION)]]],
                      Field(min_length=2, max_length=2)]
PositiveLength = Annotated[float, Field(gt=0, le=MAX_LENGTH)]


def _at_least(minimum: float, unit: str):
    """A check that a number (already > 0) is at least ``minimum``."""
    def check(value):
        if value < minimum:
            raise ValueError(f"must be at least {minimum:g}{unit}")
        return value
    return AfterValidator(check)


class Spec(BaseModel):
    """Base of every schema model: strict types, no unknown keys, finite numbers."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


class CableSpec(Spec):
    frame: Vec3
    platform: Vec3


class LayoutSpec(Spec):
    """The layout of Sec. 7: A* at the side midpoints of an equilateral triangle,
    platform points on a regular hexagon centred on P."""

    type: Literal["triangle-hexagon"] = "triangle-hexagon"
    frame_side: PositiveLength
    platform_radius: PositiveLength
    frame_height: Coordinate = 0.0


class LimitsSpec(Spec):
    tension: OpenRange
    cable_length: Optional[Range] = None
    singularity_margin: Length = 0.05
    constraint_margin: Annotated[float, Field(ge=0, lt=1)] = 0.02
    cable_clearance: Length = 0.005

    @field_validator("tension", "cable_length")
    @classmethod
    def _ordered(cls, rng):
        if rng is not None:
            if rng[0] is None:
                raise ValueError("the minimum must be a number (only the maximum may be "
                                 "null, for no upper limit)")
            if rng[0] < 0:
                raise ValueError("the minimum must be >= 0")
            if rng[1] is not None and rng[0] >= rng[1]:
                raise ValueError("must be [min, max] with min < max")
        return rng


def _joint_name(name: str) -> str:
    """A joint name: printable, no whitespace (planner.robot.hardware.joint_name_error)."""
    bad = next((c for c in name if c.isspace() or not c.isprintable()), None)
    if bad is not None:
        raise ValueError(f"a joint name must be printable without spaces, but it holds "
                         f"{describe_char(bad)}")
    return name


JointName = Annotated[str, Field(min_length=1, max_length=MAX_JOINT_NAME),
                      AfterValidator(_joint_name)]


class WinchSpec(Spec):
    drum_radius: Annotated[float, Field(gt=0, le=MAX_LENGTH), _at_least(MIN_DRUM_RADIUS, " m")]
    pitch: Length = 0.0
    gear_ratio: Annotated[float, Field(gt=0, le=MAX_GEAR_RATIO),
                          _at_least(MIN_GEAR_RATIO, "")] = 1.0
    max_speed: Optional[Annotated[float, Field(gt=0, le=MAX_MOTOR_SPEED)]] = None
    max_acceleration: Optional[Annotated[float, Field(gt=0, le=MAX_MOTOR_ACCELERATION)]] = None
    max_jerk: Optional[Annotated[float, Field(gt=0, le=MAX_MOTOR_JERK)]] = None
    #: How the drive interpolates between the CSV's rows (planner.robot.hardware.PLAYBACKS).
    playback: Literal["cubic", "linear"] = "cubic"
    #: The winches' joint names in a ROS trajectory (planner.robot.hardware.JOINT_NAMES).
    joint_names: Annotated[list[JointName], Field(min_length=3, max_length=3)] = \
        ["winch_12", "winch_34", "winch_56"]

    @field_validator("joint_names")
    @classmethod
    def _distinct(cls, names):
        for k, name in enumerate(names):
            if name in names[:k]:
                raise ValueError(f"must be three different names, but {name!r} is given "
                                 f"twice (pairs 12, 34, 56 in this order)")
        return names


#: Tags of the forms a key may take (one number or six; three principal
#: values or a 3x3 matrix).  A key's form is picked from the shape of its
#: value, so an error speaks of that form only; the tags are left out of key
#: paths (see :func:`_key_path`).
_FORM_TAGS = ("one-value", "six-values", "principal-values", "3x3-matrix")


def _stiffness_form(value):
    if isinstance(value, list):
        return "six-values"
    if isinstance(value, (int, float)):                  # a bool fails as a number
        return "one-value"
    return None


def _inertia_form(value):
    if isinstance(value, list):
        return "3x3-matrix" if any(isinstance(row, list) for row in value) \
            else "principal-values"
    return None


# The stiffness and the inertia take any finite positive value here (the
# robot file's own contract); in a problem file the elastic simulation's work
# bounds the cables' highest mode, sqrt(EA / (L m)) and the like
# (MAX_SIMULATION_STEPS).
EA = Annotated[float, Field(gt=0, le=MAX_STIFFNESS)]
InertiaValue = Annotated[float, Field(gt=0)]
InertiaEntry = float

#: EA of the cables, N: one value for all six, or one per cable (1..6).
Stiffness = Annotated[
    Union[Annotated[EA, Tag("one-value")],
          Annotated[Annotated[list[EA], Field(min_length=6, max_length=6)],
                    Tag("six-values")]],
    Discriminator(_stiffness_form, custom_error_type="stiffness_form",
                  custom_error_message="must be a number > 0 (EA of every cable, N) "
                  "or a list of six, one per cable")]

#: Inertia about the centre of mass, kg m^2: the principal values
#: [Ixx, Iyy, Izz] (body axes), or the full 3x3 matrix.
Inertia = Annotated[
    Union[Annotated[Annotated[list[InertiaValue], Field(min_length=3, max_length=3)],
                    Tag("principal-values")],
          Annotated[Annotated[list[Annotated[list[InertiaEntry],
                                             Field(min_length=3, max_length=3)]],
                              Field(min_length=3, max_length=3)],
                    Tag("3x3-matrix")]],
    Discriminator(_inertia_form, custom_error_type="inertia_form",
                  custom_error_message="must be three principal values [Ixx, Iyy, Izz] "
                  "or a 3x3 matrix, kg m^2")]


class ElasticitySpec(Spec):
    """Elastic cables: EA per cable (N) and the damping ratio of the bounce mode.

    The defaults are :data:`planner.robot.hardware.DEFAULT_STIFFNESS` and
    :data:`planner.robot.hardware.DEFAULT_DAMPING` (a test keeps them equal).
    """

    stiffness: Stiffness = 1.0e5
    damping: Annotated[float, Field(ge=0, le=MAX_DAMPING)] = 0.05


class RobotSpec(Spec):
    mass: Annotated[float, Field(gt=0, le=MAX_MASS), _at_least(MIN_MASS, " kg")]
    gravity: Annotated[float, Field(gt=0, le=MAX_GRAVITY), _at_least(MIN_GRAVITY, " m/s^2")] = 9.81
    cables: Optional[Annotated[list[CableSpec], Field(min_length=6, max_length=6)]] = None
    layout: Optional[LayoutSpec] = None
    limits: LimitsSpec
    winch: Optional[WinchSpec] = None
    home: Optional[Vec3] = None
    elasticity: ElasticitySpec = Field(default_factory=ElasticitySpec)
    #: None: the thin hexagonal plate of :func:`planner.robot.hardware.plate_inertia`.
    #: Symmetry and positive definiteness are checked by :class:`planner.Robot`.
    inertia: Optional[Inertia] = None
    com_offset: Vec3 = [0.0, 0.0, 0.0]

    @field_validator("elasticity", mode="before")
    @classmethod
    def _empty_elasticity(cls, value):
        # ``elasticity:`` with every entry commented out parses as null.
        return {} if value is None else value

    @model_validator(mode="after")
    def _one_geometry(self):
        if (self.cables is None) == (self.layout is None):
            raise ValueError("give exactly one of 'cables' (six cables) or 'layout'")
        return self


def _key_path(loc) -> tuple:
    """A pydantic error location without the tags it adds for union members
    (``constrained-float``, ``literal['natural']``, ``list[...]``) and
    without the form tags of :data:`_FORM_TAGS`."""
    return tuple(x for x in loc if isinstance(x, int)
                 or not ("-" in x or "[" in x or x in ("float", "int", "str", "bool")
                         or x in _FORM_TAGS))


#: Pydantic error types of a scalar (or an enum) that was given something else.
_SCALAR_ERRORS = {"float_type", "float_parsing", "int_type", "int_parsing", "int_from_float",
                  "string_type", "bool_type", "bool_parsing", "literal_error", "enum",
                  "finite_number"}


def _spec_in(annotation):
    """The :class:`Spec` subclass inside a type annotation, or None."""
    if isinstance(annotation, type) and issubclass(annotation, Spec):
        return annotation
    for arg in getattr(annotation, "__args__", ()):
        found = _spec_in(arg)
        if found is not None:
            return found
    return None


def _fields_at(model, loc) -> list:
    """The key names the mapping at pydantic location ``loc`` of ``model`` takes."""
    for part in loc:
        if isinstance(part, str) and part in model.model_fields:
            sub = _spec_in(model.model_fields[part].annotation)
            if sub is None:
                return []
            model = sub
    return list(model.model_fields)


def _kind(value) -> str:
    return "a list" if isinstance(value, list) else "a mapping"


def _unknown_key_message(model, err, errors, prefix) -> str:
    """``unknown key `mas` (did you mean `mass`?)``, and the required keys
    missing next to it."""
    parent, key = err["loc"][:-1], err["loc"][-1]
    close = difflib.get_close_matches(str(key), _fields_at(model, parent), n=1, cutoff=0.75)
    msg = f"unknown key `{key}`" + (f" (did you mean `{close[0]}`?)" if close else
                                   " (check its spelling in the problem-file reference)")
    missing = [e["loc"] for e in errors if e["type"] == "missing" and e["loc"][:-1] == parent]
    if missing:
        names = ", ".join(f"`{format_key(tuple(prefix) + _key_path(m))}`" for m in missing)
        msg += f"; and the required key{'s' if len(missing) > 1 else ''} {names} " \
               f"{'are' if len(missing) > 1 else 'is'} missing"
    return msg


def _reported_error(errors) -> tuple:
    """(the pydantic error to report, the inner error of a list or mapping
    it stands for, or None) among ``errors``."""
    err = errors[0]
    if err["type"] == "missing":
        # A misspelt key next to the missing one: report both, at the misspelt key.
        err = next((e for e in errors if e["type"] == "extra_forbidden"
                    and e["loc"][:-1] == err["loc"][:-1]), err)
    if isinstance(err.get("input"), (list, dict)) \
            and err["type"] not in ("missing", "extra_forbidden"):
        # A list given to a union of a number and a list: the list's own error.
        here = _key_path(err["loc"])
        inner = next((e for e in errors if len(_key_path(e["loc"])) > len(here)
                      and _key_path(e["loc"])[:len(here)] == here), None)
    else:
        inner = None
    return inner or err, inner


#: A :class:`Spec` subclass: :func:`validate` returns an instance of the model it is given.
SpecT = TypeVar("SpecT", bound=Spec)


def validate(model: type[SpecT], data: object, prefix: tuple = ()) -> SpecT:
    """Validate ``data`` against ``model``; the first error becomes an InputError.

    An unknown key names the closest known key (``difflib``) and any
    required key missing beside it; a list or a mapping where one value is
    due says so.

    Parameters
    ----------
    model : type
        A :class:`Spec` subclass.
    data : object
        Parsed YAML (dicts, lists, numbers, strings).
    prefix : tuple
        Key path of ``data`` inside the file, prepended to error paths.
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        err, inner = _reported_error(errors)
        loc = tuple(prefix) + _key_path(err["loc"])
        if err["type"] == "missing":
            raise InputError(loc, "required key is missing") from None
        if err["type"] == "extra_forbidden":
            raise InputError(loc, _unknown_key_message(model, err, errors, prefix)) from None
        msg = err["msg"]
        if inner is None and len(_key_path(err["loc"])) < len(err["loc"]) \
                and not any(x in _FORM_TAGS for x in err["loc"]):
            # A union (e.g. a number or 'natural'): name every form it accepts.
            same = [e for e in errors if _key_path(e["loc"]) == _key_path(err["loc"])]
            msg = "must match one of: " + "; ".join(dict.fromkeys(
                m[len("Input should be "):] if m.startswith("Input should be ") else m
                for m in (e["msg"] for e in same)))
            if isinstance(err.get("input"), (list, dict)) \
                    and all(e["type"] in _SCALAR_ERRORS for e in same):
                msg += f" (one value, not {_kind(err['input'])})"
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        value = err.get("input")
        if err["type"] in _SCALAR_ERRORS and isinstance(value, (list, dict)) \
                and not msg.startswith("must match one of"):
            msg += f" (one value), not {_kind(value)}"
        elif err["type"] in ("less_than_equal", "less_than"):
            msg += " (the problem-file reference's bound)"
        elif err["type"] == "float_type" and isinstance(value, int) \
                and not isinstance(value, bool) and abs(value) > 1.7e308:
            msg = "the number is too large (beyond 1e308)"
        raise InputError(loc, msg, value) from None


# ------------------------------------------------------------------ motions
class TransitionSpec(Spec):
    from_rest: Optional[Vec3] = None
    to_rest: Optional[Vec3] = None


class PeriodicSpec(Spec):
    """An ellipse p(t) = center + u cos(w t) + v sin(w t) (closed form), or a
    reference closed curve optimised into a feasible periodic motion."""

    type: Literal["periodic"]
    shape: Literal["ellipse", "figure-eight", "rounded-square", "points"] = "ellipse"
    center: Vec3
    u: Optional[Vec3] = None
    v: Vec3 = [0.0, 0.0, 0.0]
    frequency: Union[Annotated[float, Field(gt=0, le=MAX_FREQUENCY)],
                     Literal["natural"]] = "natural"
    period: Optional[Union[Annotated[float, Field(gt=0, le=MAX_PERIOD)],
                           Annotated[list[Annotated[float, Field(gt=0, le=MAX_PERIOD)]],
                                     Field(min_length=2, max_length=2)]]] = None
    points: Optional[Annotated[list[Vec3], Field(min_length=3, max_length=MAX_POINTS)]] = None
    phases: Optional[Annotated[list[Annotated[float, Field(ge=0, lt=1)]],
                               Field(max_length=MAX_POINTS)]] = None
    nodes: Annotated[int, Field(ge=MIN_TRANSCRIPTION_NODES, le=MAX_TRANSCRIPTION_NODES)] = 100
    cycles: Annotated[int, Field(ge=1, le=MAX_CYCLES)] = 3
    transition: Optional[TransitionSpec] = None


class PointToPointSpec(Spec):
    type: Literal["point-to-point"]
    start: Vec3
    targets: Annotated[list[Vec3], Field(min_length=1, max_length=MAX_TARGETS)]
    end: Optional[Vec3] = None
    objective: Literal["min-time", "min-jerk", "max-margin"] = "min-time"

    def stops(self) -> list:
        """Where the motion is at rest or turns, in order: the start, the
        targets, the end (the start when no end is given), m."""
        return [self.start, *self.targets, self.start if self.end is None else self.end]


class PathSpec(Spec):
    type: Literal["path"]
    waypoints: Annotated[list[Vec3], Field(min_length=2, max_length=MAX_WAYPOINTS)]
    stops: Annotated[list[Annotated[int, Field(ge=0, lt=MAX_WAYPOINTS)]],
                     Field(max_length=MAX_WAYPOINTS)] = []


MOTIONS: dict[str, type[Spec]] = {"periodic": PeriodicSpec, "point-to-point": PointToPointSpec,
                                  "path": PathSpec}


class UncertaintySpec(Spec):
    """What is not known exactly about the robot (:class:`planner.simulate.robust.Uncertainty`)."""

    mass: Annotated[float, Field(ge=0, lt=1)] = 0.0
    com_offset: Annotated[float, Field(ge=0, le=1.0)] = 0.0
    length_error: Annotated[float, Field(ge=0, le=1.0)] = 0.0
    stiffness: Annotated[float, Field(ge=0, lt=1)] = 0.0
    winch_lag: Annotated[float, Field(ge=0, le=MAX_WINCH_LAG)] = 0.0
    #: [lo, hi] of the damping ratio (default: 0 to 4 x robot.elasticity.damping).
    damping: Optional[Annotated[list[Annotated[float, Field(ge=0, le=MAX_DAMPING_RATIO)]],
                                Field(min_length=2, max_length=2)]] = None

    @field_validator("damping")
    @classmethod
    def _damping_ordered(cls, rng):
        if rng is not None and rng[0] > rng[1]:
            raise ValueError("must be [lo, hi] with lo <= hi (damping ratios)")
        return rng


class OutputSpec(Spec):
    rate: Annotated[float, Field(ge=10, le=100_000)] = 1000.0
    lead_in: bool = False
    csv: Optional[str] = None
    plot: Optional[str] = None
