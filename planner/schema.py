"""Typed schema of the robot part of a problem file (pydantic models).

The schema rejects unknown keys, wrong types (a string where a number is
due, a boolean for a number), non-finite numbers and out-of-range values.
The physics checks that need the whole geometry (parallelograms, collinear
A*, architectural singularity) live in :mod:`planner.robot`.

Pydantic was chosen for the schema: it is maintained, gives every error
with its key path (``loc``), and keeps the schema next to the types.
"""

from __future__ import annotations

from typing import Annotated, Literal, Optional, Union

from pydantic import (BaseModel, ConfigDict, Discriminator, Field, Tag, ValidationError,
                      field_validator, model_validator)

from .errors import InputError

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Range = Annotated[list[float], Field(min_length=2, max_length=2)]
#: [min, max] whose max may be null: no upper limit.
OpenRange = Annotated[list[Optional[float]], Field(min_length=2, max_length=2)]
Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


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
    frame_side: Positive
    platform_radius: Positive
    frame_height: float = 0.0


class LimitsSpec(Spec):
    tension: OpenRange
    cable_length: Optional[Range] = None
    singularity_margin: NonNegative = 0.05
    constraint_margin: Annotated[float, Field(ge=0, lt=1)] = 0.02
    cable_clearance: NonNegative = 0.005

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


class WinchSpec(Spec):
    drum_radius: Positive
    pitch: NonNegative = 0.0
    gear_ratio: Positive = 1.0
    max_speed: Optional[Positive] = None
    max_acceleration: Optional[Positive] = None
    max_jerk: Optional[Positive] = None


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


#: EA of the cables, N: one value for all six, or one per cable (1..6).
Stiffness = Annotated[
    Union[Annotated[Positive, Tag("one-value")],
          Annotated[Annotated[list[Positive], Field(min_length=6, max_length=6)],
                    Tag("six-values")]],
    Discriminator(_stiffness_form, custom_error_type="stiffness_form",
                  custom_error_message="must be a number > 0 (EA of every cable, N) "
                  "or a list of six, one per cable")]

#: Inertia about the centre of mass, kg m^2: the principal values
#: [Ixx, Iyy, Izz] (body axes), or the full 3x3 matrix.
Inertia = Annotated[
    Union[Annotated[Annotated[list[Positive], Field(min_length=3, max_length=3)],
                    Tag("principal-values")],
          Annotated[Annotated[list[Vec3], Field(min_length=3, max_length=3)],
                    Tag("3x3-matrix")]],
    Discriminator(_inertia_form, custom_error_type="inertia_form",
                  custom_error_message="must be three principal values [Ixx, Iyy, Izz] "
                  "or a 3x3 matrix, kg m^2")]


class ElasticitySpec(Spec):
    """Elastic cables: EA per cable (N) and the damping ratio of the bounce mode.

    The defaults are :data:`planner.robot.DEFAULT_STIFFNESS` and
    :data:`planner.robot.DEFAULT_DAMPING` (a test keeps them equal).
    """

    stiffness: Stiffness = 1.0e5
    damping: NonNegative = 0.05


class RobotSpec(Spec):
    mass: Positive
    gravity: Positive = 9.81
    cables: Optional[Annotated[list[CableSpec], Field(min_length=6, max_length=6)]] = None
    layout: Optional[LayoutSpec] = None
    limits: LimitsSpec
    winch: Optional[WinchSpec] = None
    home: Optional[Vec3] = None
    elasticity: ElasticitySpec = Field(default_factory=ElasticitySpec)
    #: None: the thin hexagonal plate of :func:`planner.robot.plate_inertia`.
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


def validate(model: type[Spec], data, prefix=()) -> Spec:
    """Validate ``data`` against ``model``; the first error becomes an InputError.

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
        err = errors[0]
        loc = tuple(prefix) + _key_path(err["loc"])
        msg = err["msg"]
        if len(_key_path(err["loc"])) < len(err["loc"]) \
                and not any(x in _FORM_TAGS for x in err["loc"]):
            # A union (e.g. a number or 'natural'): name every form it accepts.
            same = [e["msg"] for e in errors if _key_path(e["loc"]) == _key_path(err["loc"])]
            msg = "must match one of: " + "; ".join(dict.fromkeys(
                m[len("Input should be "):] if m.startswith("Input should be ") else m
                for m in same))
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        if err["type"] == "missing":
            raise InputError(loc, "required key is missing") from None
        if err["type"] == "extra_forbidden":
            raise InputError(loc, "unknown key (check its spelling in the problem-file "
                             "reference)") from None
        raise InputError(loc, msg, err.get("input")) from None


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
    frequency: Union[Annotated[float, Field(gt=0)], Literal["natural"]] = "natural"
    period: Optional[Union[Annotated[float, Field(gt=0)],
                           Annotated[list[Annotated[float, Field(gt=0)]],
                                     Field(min_length=2, max_length=2)]]] = None
    points: Optional[Annotated[list[Vec3], Field(min_length=3)]] = None
    phases: Optional[list[Annotated[float, Field(ge=0, lt=1)]]] = None
    nodes: Annotated[int, Field(ge=10, le=2000)] = 100
    cycles: Annotated[int, Field(ge=1, le=1000)] = 3
    transition: Optional[TransitionSpec] = None


class PointToPointSpec(Spec):
    type: Literal["point-to-point"]
    start: Vec3
    targets: Annotated[list[Vec3], Field(min_length=1)]
    end: Optional[Vec3] = None
    objective: Literal["min-time", "min-jerk", "max-margin"] = "min-time"


class PathSpec(Spec):
    type: Literal["path"]
    waypoints: Annotated[list[Vec3], Field(min_length=2)]
    stops: list[Annotated[int, Field(ge=0)]] = []


MOTIONS = {"periodic": PeriodicSpec, "point-to-point": PointToPointSpec, "path": PathSpec}


class OutputSpec(Spec):
    rate: Annotated[float, Field(ge=10, le=100_000)] = 1000.0
    lead_in: bool = False
    csv: Optional[str] = None
    plot: Optional[str] = None
