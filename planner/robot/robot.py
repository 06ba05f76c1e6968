"""Robot geometry (paper Sec. 2): cables, parallelograms, derived points.

Cables are numbered 1..6 in the user's order; pairs (1,2), (3,4), (5,6) form
the three parallelograms.  In code the pairs are indexed k = 0, 1, 2 and the
cables i = 0..5, so pair k holds cables 2k and 2k+1.

Derived quantities (all constant for a given robot):

- ``astar`` (3, 3): auxiliary points a*_ij = a_i - b_i = a_j - b_j (Sec. 3).
- ``d`` (3, 3): d_ij = b_i - b_j.
- plane Pi through the three A*: ``plane_point`` (3,), ``plane_normal`` (3,),
  the upward unit normal.
- ``orientation``: +1 when the A* are numbered as the paper's Eqs. 9-10
  assume, -1 for the opposite order.  Every formula in
  :mod:`planner.robot.kinetostatics` is written so that the result is right for
  either order.
- ``special``: P lies on all three segments B_iB_j (Sec. 4); then the tension
  ratios ``sigma`` (3,) of Eq. 18 are constant.

Beyond the paper's rigid model the robot also carries what the elastic
simulation and the stretch-compensated export need: ``elasticity``
(:class:`Elasticity`: EA of each cable and the damping ratio of the bounce
mode), ``inertia`` (3, 3) about the real centre of mass, and ``com_offset``
(3,), the real centre of mass minus P in the body frame.

About the numbering convention: with P below Pi and the platform at rest,
Eq. 9 gives mu_ij > 0 exactly when A*_12, A*_34, A*_56 run counter-clockwise
seen from above, i.e. clockwise when one looks along +z (from below).  That is
the order the paper calls clockwise "seen along the positive z direction".
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional, cast

import numpy as np
from numpy.typing import ArrayLike

from . import kinetostatics
from ..files import schema
from ..errors import InputError, real_array, real_number
from .hardware import (DEFAULT_DAMPING, DEFAULT_STIFFNESS, Elasticity, Limits, Winch,
                       inertia_tensor, plate_inertia)
from .layouts import triangle_hexagon_layout
from .workspace import in_static_workspace
from ..files.yamlio import load_yaml

if TYPE_CHECKING:
    from .uncertainty import Uncertainty
import os

#: Parallelogram closure tolerance |(a_i - a_j) - (b_i - b_j)|, metres.
#: Numbers typed to 6 decimals (rounding error <= 5e-7 per coordinate, four
#: coordinates per difference) stay well inside it.
PARALLELOGRAM_TOL = 1e-5
#: Distance of P from a line B_iB_j below which P counts as on it, metres.
SEGMENT_TOL = 1e-5
#: Relative size below which a cross product counts as zero (parallel vectors).
PARALLEL_TOL = 1e-9


#: The public names, with the parts :mod:`planner.robot.hardware` defines that a
#: :class:`Robot` is made of and the layout of :mod:`planner.robot.layouts`
#: (importable from here too).
__all__ = ["Robot", "triangle_hexagon_layout", "PAIRS", "PAIR_NAMES", "PARALLELOGRAM_TOL",
           "SEGMENT_TOL", "PARALLEL_TOL", "Limits", "Winch", "Elasticity", "plate_inertia",
           "DEFAULT_STIFFNESS", "DEFAULT_DAMPING"]

PAIRS = ((0, 1), (2, 3), (4, 5))
PAIR_NAMES = ("12", "34", "56")


class Robot:
    """A purely translational cable-suspended robot with three parallelograms.

    Parameters
    ----------
    frame : array_like, shape (6, 3)
        Cable exit points a_i on the frame, m.
    platform : array_like, shape (6, 3)
        Cable attachment points b_i on the platform, relative to the centre of
        mass P, m.
    mass : float
        Platform mass m, kg.
    gravity : float
        g, m/s^2, acting along -z.
    limits : Limits
    winch : Winch or None
    home : array_like, shape (3,), optional
        Pose where the winch encoders read zero; default :meth:`default_home`.
    elasticity : Elasticity, optional
        EA per cable and the damping ratio of the bounce mode; default
        ``Elasticity()``: :data:`DEFAULT_STIFFNESS` for every cable,
        :data:`DEFAULT_DAMPING`.
    inertia : array_like, shape (3,) or (3, 3), optional
        Inertia about the real centre of mass in the body axes, kg m^2: the
        principal values [Ixx, Iyy, Izz] or a symmetric positive definite
        matrix.  Default :func:`plate_inertia` ``(platform, mass)``.
    com_offset : array_like, shape (3,), optional
        Real centre of mass minus P in the body frame, m; default zero.
    uncertainty : planner.robot.uncertainty.Uncertainty, optional
        What is not known exactly (a problem file's ``uncertainty:``); None
        for a robot known exactly.

    Attributes
    ----------
    elasticity : Elasticity
    inertia : ndarray, shape (3, 3)
        kg m^2, about the centre of mass, body axes.
    com_offset : ndarray, shape (3,)
        m, body frame.
    uncertainty : Uncertainty or None

    The planner and the verifier use the paper's rigid model (cables that do
    not stretch), with the centre of mass at P + ``com_offset`` (the moment
    m c x (pdd - g) it adds moves tension inside each pair) and every
    tension bounded over ``uncertainty``'s mass and centre-of-mass errors
    (:mod:`planner.robot.kinetostatics`); ``elasticity`` and ``inertia`` are for
    the elastic simulation and the stretch-compensated export.

    Raises
    ------
    TypeError
        For a number or array argument that is not of real numbers
        (complex, object, text...: :func:`planner.errors.real_array`), e.g.
        ``Robot: frame must be an array of real numbers, got complex128``.
    InputError
        For a geometry that is not three parallelograms, collinear A*, a
        vertical plane Pi, or an architecturally singular design; the key
        path names the entry (``cables[i].frame`` ...).  Likewise for an
        inertia that is not symmetric positive definite (``inertia``) and a
        non-finite ``com_offset``.
    """

    def __init__(self, frame: ArrayLike, platform: ArrayLike, mass: float, gravity: float = 9.81,
                 limits: Limits = Limits(), winch: Optional[Winch] = None,
                 home: Optional[ArrayLike] = None, *, elasticity: Optional[Elasticity] = None,
                 inertia: Optional[ArrayLike] = None, com_offset: Optional[ArrayLike] = None,
                 uncertainty: Optional[Uncertainty] = None):
        self.frame = np.array(real_array(frame, "frame", "Robot")).reshape(6, 3)
        self.platform = np.array(real_array(platform, "platform", "Robot")).reshape(6, 3)
        self.mass = real_number(mass, "mass", "Robot")
        self.gravity = real_number(gravity, "gravity", "Robot")
        self.limits = limits
        self.winch = winch
        if elasticity is None:
            elasticity = Elasticity()
        elif not isinstance(elasticity, Elasticity):
            raise TypeError(f"elasticity must be an Elasticity or None, not "
                            f"{type(elasticity).__name__}")
        self.elasticity = elasticity
        self.inertia = plate_inertia(self.platform, self.mass) if inertia is None \
            else inertia_tensor(inertia)
        if com_offset is None:
            self.com_offset = np.zeros(3)
        else:
            offset = np.array(real_array(com_offset, "com_offset", "Robot"))
            if offset.shape != (3,) or not np.all(np.isfinite(offset)):
                raise InputError(("robot", "com_offset"), "must be three finite numbers "
                                 "[x, y, z], m", np.asarray(com_offset).tolist())
            self.com_offset = offset
        self.uncertainty = uncertainty
        self._derive()
        self.home = self.default_home() if home is None \
            else np.array(real_array(home, "home", "Robot"))

    # ------------------------------------------------------------------ set-up
    def _derive(self) -> None:
        a, b = self.frame, self.platform
        astar = np.empty((3, 3))
        for k, (i, j) in enumerate(PAIRS):
            gap = np.linalg.norm((a[i] - a[j]) - (b[i] - b[j]))
            if gap > PARALLELOGRAM_TOL:
                raise InputError(
                    ("robot", "cables", j),
                    f"cables {i + 1} and {j + 1} do not form a parallelogram: "
                    f"|(a_{i + 1} - a_{j + 1}) - (b_{i + 1} - b_{j + 1})| = {gap:.3g} m "
                    f"> {PARALLELOGRAM_TOL:g} m")
            astar[k] = 0.5 * ((a[i] - b[i]) + (a[j] - b[j]))
        d = b[0::2] - b[1::2]
        scale = max(np.ptp(astar, axis=0).max(), np.abs(b).max(), 1e-300)
        for k, (i, j) in enumerate(PAIRS):
            if np.linalg.norm(d[k]) <= PARALLELOGRAM_TOL:
                raise InputError(("robot", "cables", j, "platform"),
                                 f"cables {i + 1} and {j + 1} attach at the same platform "
                                 "point: the pair cannot stop the platform rotating",
                                 b[j].tolist())
        unit_d = d / np.linalg.norm(d, axis=1, keepdims=True)
        if max(np.linalg.norm(np.cross(unit_d[0], unit_d[1])),
               np.linalg.norm(np.cross(unit_d[0], unit_d[2]))) <= 1e-6:
            raise InputError(("robot", "cables"),
                             "all three d_ij = b_i - b_j are parallel: the design is "
                             "architecturally singular (free rotation about d)")
        n_raw = np.cross(astar[1] - astar[0], astar[2] - astar[0])
        if np.linalg.norm(n_raw) <= PARALLEL_TOL * scale ** 2:
            raise InputError(("robot", "cables"),
                             "the auxiliary points A*_12, A*_34, A*_56 (a_i - b_i) are "
                             "collinear: no plane Pi, the robot is always singular")
        if abs(n_raw[2]) <= 1e-6 * np.linalg.norm(n_raw):
            raise InputError(("robot", "cables"),
                             "the plane Pi through A*_12, A*_34, A*_56 is vertical: "
                             "the platform cannot hang below it")
        self.orientation = 1 if n_raw[2] > 0 else -1
        self.astar = astar
        self.d = d
        self.plane_point = astar.mean(axis=0)
        self.plane_normal = self.orientation * n_raw / np.linalg.norm(n_raw)
        self.scale = float(scale)

        # Special architecture (Sec. 4): P on every segment B_iB_j.
        bj = b[1::2]
        dist = np.linalg.norm(np.cross(b[0::2], bj), axis=1) / np.linalg.norm(d, axis=1)
        t = -np.einsum("ij,ij->i", bj, d) / np.einsum("ij,ij->i", d, d)
        # Strictly inside the segments: with P at an end point B_i or B_j one
        # cable of the pair would always be slack (sigma = 0 or 1).
        self.special = bool(np.all(dist <= SEGMENT_TOL) and np.all((t > 0) & (t < 1)))
        # Eq. 18 in the robust form sigma_i = -b_j.d / |d|^2 = alpha / (alpha - 1).
        self.sigma = t if self.special else None

        self._validate_crossings()

        if kinetostatics.is_architecturally_singular(self):
            raise InputError(("robot", "cables"),
                             "the parallelogram normals n_12, n_34, n_56 are coplanar at "
                             "every pose: the design is architecturally singular")

    def _validate_crossings(self) -> None:
        """Reject cable pairs that cross at every pose (Sec. 6, footnote 5).

        Cables i, k of different parallelograms, both parametrised from the
        frame (s = 0) to the platform (s = 1), meet at the same s wherever
        (1 - s)(a*_i - a*_k) + (b_i - b_k) = 0, whatever p is: that needs
        b_i - b_k parallel to a*_k - a*_i with a ratio in [0, 1].
        """
        for i in range(6):
            for k in range(i + 1, 6):
                if i // 2 == k // 2:
                    continue
                da = self.astar[k // 2] - self.astar[i // 2]
                db = self.platform[i] - self.platform[k]
                if np.linalg.norm(np.cross(da, db)) > 1e-9 * max(np.dot(da, da), 1e-300):
                    continue
                ratio = np.dot(db, da) / np.dot(da, da)
                if -1e-12 <= ratio <= 1 + 1e-12:
                    raise InputError(("robot", "cables", k),
                                     f"cables {i + 1} and {k + 1} cross each other at every "
                                     f"pose ({100 * (1 - ratio):.1f}% of the way down from "
                                     "the frame): b_i - b_k is parallel to a*_k - a*_i "
                                     "(paper Sec. 6, footnote 5)")

    # -------------------------------------------------------------- builders
    @classmethod
    def from_dict(cls, data: object, prefix: tuple = ("robot",)) -> "Robot":
        """Build a robot from the ``robot:`` mapping of a problem file.

        Parameters
        ----------
        data : dict
            Keys as in the problem-file reference (``mass``, ``gravity``,
            ``cables`` or ``layout``, ``limits``, ``winch``, ``home``,
            ``elasticity``, ``inertia``, ``com_offset``).
        prefix : tuple
            Key path of ``data`` in its file, for error messages.

        Raises
        ------
        InputError
            Naming the key path and value of the first problem found.
        """
        spec = schema.validate(schema.RobotSpec, data, prefix)
        return cls.from_spec(spec, prefix)

    @classmethod
    def from_spec(cls, spec: "schema.RobotSpec", prefix: tuple = ("robot",)) -> "Robot":
        """Build a robot from a validated :class:`planner.files.schema.RobotSpec`."""
        if spec.layout is not None:
            lay = spec.layout
            if lay.platform_radius <= lay.frame_side / 2:
                raise InputError(tuple(prefix) + ("layout", "platform_radius"),
                                 f"must exceed frame_side / 2 = {lay.frame_side / 2:g}: "
                                 "with the exit points inside the triangle sides, cables "
                                 "of neighbouring hexagon vertices cross at every pose "
                                 "(paper Sec. 6, footnote 5)", lay.platform_radius)
            frame, platform = triangle_hexagon_layout(lay.frame_side, lay.platform_radius,
                                                      lay.frame_height)
        else:
            assert spec.cables is not None      # the schema wants a layout or the cables
            frame = [c.frame for c in spec.cables]
            platform = [c.platform for c in spec.cables]
        lim = spec.limits
        low = cast(float, lim.tension[0])       # the schema refuses a null minimum
        limits = Limits(tension=(low, np.inf if lim.tension[1] is None else lim.tension[1]),
                        cable_length=None if lim.cable_length is None
                        else (lim.cable_length[0], lim.cable_length[1]),
                        singularity_margin=lim.singularity_margin,
                        constraint_margin=lim.constraint_margin,
                        cable_clearance=lim.cable_clearance)
        winch = None if spec.winch is None else Winch(**spec.winch.model_dump())
        try:
            elasticity = Elasticity(spec.elasticity.stiffness, spec.elasticity.damping)
            robot = cls(frame, platform, spec.mass, spec.gravity, limits, winch, spec.home,
                        elasticity=elasticity, inertia=spec.inertia,
                        com_offset=spec.com_offset)
        except InputError as err:
            # Robot() names keys from "robot"; re-root them under prefix.
            raise InputError(tuple(prefix) + err.key[1:], err.message, err.value) from None
        if spec.home is not None:
            robot._validate_home(tuple(prefix) + ("home",))
        return robot

    @classmethod
    def from_yaml(cls, path: str | os.PathLike) -> "Robot":
        """Load the robot of a problem file (its ``robot:`` mapping) or of a
        file that holds only the robot mapping."""
        doc = load_yaml(path)
        data, prefix = (doc.data["robot"], ("robot",)) if isinstance(doc.data, dict) \
            and "robot" in doc.data else (doc.data, ())
        try:
            return cls.from_dict(data, prefix)
        except InputError as err:
            raise doc.locate(err) from None

    # ------------------------------------------------------------ quantities
    def default_home(self) -> np.ndarray:
        """The default home pose: the centre of the static workspace at a
        natural working depth.

        The depth below Pi (along its normal, under the A* centroid) is the
        one at which a cable to the farthest A* makes 45 degrees with the
        vertical, at least twice the singularity margin, kept inside the
        cable-length limits when those allow it.  In the horizontal plane at
        that depth, home is the point where the smallest static cable tension
        is largest (a grid search refined twice): the centroid for a
        symmetric special layout, the deepest point of the SEW otherwise.

        Returns
        -------
        ndarray, shape (3,)
        """
        c = self.plane_point
        reach = np.max(np.linalg.norm((self.astar - c)[:, :2], axis=1))
        depth = max(reach, 2 * self.limits.singularity_margin)
        lengths = self.limits.cable_length
        if lengths is not None:
            rho = np.hypot(reach, depth)
            rho = min(max(rho, lengths[0]), lengths[1])
            depth = np.sqrt(max(rho ** 2 - reach ** 2, 0.0))
        # Nearest depths first: the preferred one, then shallower and deeper.
        depths = depth * np.array([1, 0.8, 1.25, 0.6, 1.6, 0.45, 2.2, 3.0, 4.0])
        depths = depths[depths > self.limits.singularity_margin] if np.any(
            depths > self.limits.singularity_margin) else depths
        for dz in depths:
            home = self._most_tensioned(c - self.plane_normal * dz)
            if home is not None:
                return home
        return c - self.plane_normal * depth

    def _most_tensioned(self, centre):
        """In the horizontal plane through ``centre``, the point where the
        smallest static cable tension is largest, or None if no point there
        has all tensions positive.  ``centre`` itself is tried first and wins
        ties."""
        lo, hi = self.astar[:, :2].min(axis=0), self.astar[:, :2].max(axis=0)
        half, mid = 0.55 * (hi - lo), 0.5 * (lo + hi)
        gx, gy = (g.ravel() for g in np.meshgrid(np.linspace(-1, 1, 41), np.linspace(-1, 1, 41)))
        best, found = centre, False
        for _ in range(3):
            pts = np.vstack([best, np.column_stack(
                [mid[0] + half[0] * gx, mid[1] + half[1] * gy, np.full(gx.size, centre[2])])])
            with np.errstate(all="ignore"):
                st = kinetostatics.evaluate(self, pts, np.zeros_like(pts))
            worst = np.where(st.h > 0, np.nan_to_num(st.tensions.min(axis=1), nan=-np.inf),
                             -np.inf)
            k = int(np.argmax(worst))
            if not worst[k] > 0:
                break
            best, found = pts[k], True
            mid, half = best[:2], half / 10
        return best if found else None

    def _validate_home(self, key) -> None:
        if not in_static_workspace(self, self.home[None, :])[0]:
            raise InputError(key, "the home pose must lie inside the static "
                             "workspace (the platform rests there)", self.home.tolist())

    def height_below_plane(self, p: ArrayLike) -> np.ndarray:
        """Distance of P below plane Pi along its upward normal, m, shape (N,).

        TypeError for a ``p`` that is not of real numbers
        (:func:`planner.errors.real_array`)."""
        p = np.atleast_2d(real_array(p, "p", "height_below_plane"))
        return (self.plane_point - p) @ self.plane_normal

    def cable_lengths(self, p: ArrayLike) -> np.ndarray:
        """Cable lengths rho_i = |a_i - p - b_i|, m.

        Parameters
        ----------
        p : array_like, shape (N, 3) or (3,)

        Returns
        -------
        ndarray, shape (N, 6)

        Raises
        ------
        TypeError
            For a ``p`` that is not of real numbers (complex, object,
            text...: :func:`planner.errors.real_array`).
        """
        p = np.atleast_2d(real_array(p, "p", "cable_lengths"))
        return np.linalg.norm((self.frame - self.platform)[None, :, :] - p[:, None, :], axis=2)

    def total_tensions(self, p: ArrayLike, pdd: ArrayLike) -> np.ndarray:
        """Total tensions tau_tot,ij of the three pairs (Eq. 7), N, shape (N, 3)."""
        return kinetostatics.total_tensions(self, p, pdd)

    def mu(self, p: ArrayLike, pdd: ArrayLike) -> np.ndarray:
        """The positivity functions mu_ij of Eq. 9, m^3/s^2, shape (N, 3).

        Normalised to the numbering of the A* (see the module docstring), so
        that with P below Pi, mu_ij > 0 exactly when tau_tot,ij > 0.
        """
        return kinetostatics.mu(self, p, pdd)

    def cable_tensions(self, p: ArrayLike, pdd: ArrayLike) -> np.ndarray:
        """The six cable tensions tau_1..tau_6, N, shape (N, 6): Eq. 12 per
        sample for a general layout, the constant sigma of Eq. 18 for a
        special one."""
        return kinetostatics.cable_tensions(self, p, pdd)

    def tension_ratios(self, p: ArrayLike, pdd: ArrayLike) -> np.ndarray:
        """sigma_1, sigma_3, sigma_5 (Eqs. 12-15), shape (N, 3)."""
        return kinetostatics.tension_ratios(self, p, pdd)

    def to_dict(self) -> dict:
        """The resolved robot as plain data (what the export sidecar records)."""
        lim = self.limits
        out = {
            "mass": self.mass, "gravity": self.gravity,
            "cables": [{"frame": self.frame[i].tolist(), "platform": self.platform[i].tolist()}
                       for i in range(6)],
            "limits": {"tension": list(lim.tension),
                       "cable_length": None if lim.cable_length is None else list(lim.cable_length),
                       "singularity_margin": lim.singularity_margin,
                       "constraint_margin": lim.constraint_margin,
                       "cable_clearance": lim.cable_clearance},
            "home": self.home.tolist(),
            "elasticity": self.elasticity.to_dict(),
            "inertia": self.inertia.tolist(),
            "com_offset": self.com_offset.tolist(),
        }
        if self.uncertainty is not None:
            out["uncertainty"] = self.uncertainty.to_dict()
        if self.winch is not None:
            out["winch"] = {k: getattr(self.winch, k) for k in
                            ("drum_radius", "pitch", "gear_ratio", "max_speed",
                             "max_acceleration", "max_jerk", "playback")}
            out["winch"]["joint_names"] = list(self.winch.joint_names)
        return out

    def __repr__(self) -> str:
        kind = "special" if self.special else "general"
        return f"Robot({kind} layout, mass={self.mass:g} kg, A*={self.astar.round(4).tolist()})"
