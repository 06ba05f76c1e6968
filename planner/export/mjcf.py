"""The robot as an MJCF model for MuJoCo (``planner model PROBLEM --mjcf OUT.xml``).

:func:`mjcf_model` writes the model text, :func:`write_mjcf` writes it to a
file atomically.  The model, in MuJoCo's terms:

- the frame's cable exits A_i are world sites ``a1`` .. ``a6``;
- the platform is a free body ``platform`` whose origin is P, placed at the
  home pose, with the robot's mass, its inertia tensor about the real
  centre of mass and that centre at ``com_offset`` (body frame); the
  attachment points B_i are its sites ``b1`` .. ``b6`` (P + R b_i);
- six spatial tendons ``cable_1`` .. ``cable_6`` run from A_i to B_i.  Each
  carries the robot file's cable law as MuJoCo can hold it natively: a
  stiffness EA_i / L0_i(home), a dead-band spring length ``0 L0_i(home)``
  (so the spring only pulls: zero force while the tendon is shorter than its
  unstretched length) and a damping beta EA_i / L0_i(home), beta = 2 zeta /
  omega_ax (:func:`planner.robot.elastic.damping_time`);
- six tendon actuators ``winch_12_cable_1`` .. (two a winch, one on each
  cable of its pair), control = the cable the winch has paid out since
  home, m (r_eff x the drum angle theta of the CSV), gain EA_i / L0_i(home):
  a force k Delta along the tendon moves the spring's rest length by Delta.

Opened in MuJoCo's viewer, the platform hangs at home in static
equilibrium (L0_i(home) is the assembly of :func:`planner.robot.elastic.home_state`),
and the winch sliders move it.  That native law is close to the project's
but not equal to it: MuJoCo's tendon damping is bilateral (it also acts on a
slack cable), the rate of the winch does not enter the damper, the stiffness
stays EA / L0(home) while the winch changes L0, and the actuator force does
not switch off with the spring.  :mod:`planner.simulate.mujoco_engine`
therefore switches these native forces off and applies the project's law
exactly (docs/simulation.md, "MuJoCo as a second judge"); it reads EA_i,
L0_i(home) and beta from this model's tendons.

Custom numerics keep what a player needs besides: ``cspr_effective_radius``
(m of cable per drum radian), ``cspr_home_command`` (the three commanded pair
lengths at home, m) and ``cspr_damping_ratio``.

The timestep: MuJoCo's default integrator (semi-implicit Euler, the one used
here) is stable for omega dt < 2 like the project's velocity Verlet, but it
evaluates the damper with the velocity of the step's start, an error of
first order in dt.  The step is therefore a quarter of the project's:
omega dt <= :data:`MUJOCO_STEP_FACTOR` = 0.125 with omega the bound of
:func:`planner.problem.problem.highest_mode_bound` (the engine uses the
computed modes of its start pose, and rounds the step to divide the CSV's
row interval).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Optional
from xml.sax.saxutils import quoteattr

import numpy as np

from ..files.atomic import atomic_write
from ..robot.elastic import damping_time, home_command, home_state
from ..robot.robot import PAIR_NAMES

if TYPE_CHECKING:
    from ..robot.robot import Robot
    from ..simulate.case import Case

#: omega_max * dt of the MuJoCo step: a quarter of the project simulator's
#: 0.5 (:data:`planner.simulate.stream.STEP_FACTOR`), for MuJoCo's
#: first-order treatment of the damper (module docstring).
MUJOCO_STEP_FACTOR = 0.125


def _num(x) -> str:
    """Numbers as MJCF text, 17 significant digits (they read back exactly)."""
    return " ".join(f"{float(v):.17g}" for v in np.atleast_1d(np.asarray(x, dtype=float)))


def cable_constants(robot: Robot, case: Optional[Case] = None) -> dict:
    """The per-cable constants of the model: ``ea`` (N, (6,)), ``l0_home``
    (m, (6,): the assembly, L0_i(home) = rho_i / (1 + tau_i / EA_i) with the
    robot file's EA), ``stiffness`` (EA / L0(home), N/m), ``beta`` (s) and
    ``zeta`` of the case (the robot file's by default)."""
    from ..simulate.case import Case as CaseType
    case = case or CaseType.of(robot)
    _, _, l0_home = home_state(robot)
    ea = np.asarray(case.stiffness, dtype=float)
    beta = damping_time(robot, ea, case.damping)
    return {"ea": ea, "l0_home": l0_home, "stiffness": ea / l0_home, "beta": beta,
            "zeta": float(case.damping)}


def default_timestep(robot: Robot) -> float:
    """The model's step, s: :data:`MUJOCO_STEP_FACTOR` / the highest-mode
    bound of the robot on its cables at home."""
    from ..problem.problem import highest_mode_bound
    bound = highest_mode_bound(robot)
    return MUJOCO_STEP_FACTOR / bound if np.isfinite(bound) and bound > 0 else 1e-4


def _body(robot: Robot, case: Case) -> list:
    """The platform body's lines: free joint, inertial, a plate to see, sites."""
    mass = case.mass or robot.mass
    i = np.asarray(case.inertia, dtype=float)
    radius = max(float(np.max(np.linalg.norm(robot.platform[:, :2], axis=1))), 1e-3)
    lines = [f'    <body name="platform" pos="{_num(robot.home)}">',
             '      <freejoint name="platform"/>',
             f'      <inertial pos="{_num(case.com_offset)}" mass="{_num(mass)}" '
             f'fullinertia="{_num([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])}"/>',
             f'      <geom name="plate" type="cylinder" size="{_num([radius, 0.005])}" '
             'contype="0" conaffinity="0" rgba="0.3 0.5 0.8 0.6"/>']
    lines += [f'      <site name="b{k + 1}" pos="{_num(b)}" size="0.01" rgba="0.9 0.3 0.1 1"/>'
              for k, b in enumerate(robot.platform)]
    return lines + ["    </body>"]


def _cables(robot: Robot, const: dict) -> list:
    """The tendon and actuator sections."""
    lines = ["  <tendon>"]
    for k in range(6):
        stiff = const["stiffness"][k]
        lines += [f'    <spatial name="cable_{k + 1}" stiffness="{_num(stiff)}" '
                  f'damping="{_num(const["beta"] * stiff)}" '
                  f'springlength="0 {_num(const["l0_home"][k])}" width="0.003" '
                  'rgba="0.2 0.2 0.2 1">',
                  f'      <site site="a{k + 1}"/>', f'      <site site="b{k + 1}"/>',
                  "    </spatial>"]
    lines += ["  </tendon>", "  <actuator>"]
    for k in range(6):
        lines.append(f'    <general name="winch_{PAIR_NAMES[k // 2]}_cable_{k + 1}" '
                     f'tendon="cable_{k + 1}" gainprm="{_num(const["stiffness"][k])}" '
                     'ctrllimited="true" ctrlrange="-1 1"/>')
    return lines + ["  </actuator>"]


def mjcf_model(robot: Robot, case: Optional[Case] = None,
               timestep: Optional[float] = None) -> str:
    """The robot as MJCF text (module docstring).

    Parameters
    ----------
    robot : Robot
    case : planner.simulate.Case, optional
        The simulated parameters (mass, inertia, CoM offset, EA, damping);
        default the robot file's (:meth:`planner.simulate.Case.of`).  The
        unstretched home lengths stay the robot file's assembly.
    timestep : float, optional
        s; default :func:`default_timestep`.

    Returns
    -------
    str
        An MJCF document (``mujoco.MjModel.from_xml_string`` loads it).
    """
    from ..simulate.case import Case as CaseType
    case = case or CaseType.of(robot)
    const = cable_constants(robot, case)
    dt = default_timestep(robot) if timestep is None else float(timestep)
    r_eff = robot.winch.effective_radius if robot.winch is not None else 0.0
    head = [f"<mujoco model={quoteattr('cspr-planner robot')}>",
            "  <!-- written by planner model --mjcf: see planner/export/mjcf.py -->",
            '  <compiler angle="radian" inertiafromgeom="false"/>',
            f'  <option timestep="{_num(dt)}" gravity="0 0 {_num(-robot.gravity)}" '
            'integrator="Euler"/>',
            "  <custom>",
            f'    <numeric name="cspr_effective_radius" data="{_num(r_eff)}"/>',
            f'    <numeric name="cspr_home_command" data="{_num(home_command(robot))}"/>',
            f'    <numeric name="cspr_damping_ratio" data="{_num(const["zeta"])}"/>',
            "  </custom>",
            "  <worldbody>",
            '    <light pos="0 0 3" dir="0 0 -1" directional="true"/>']
    sites = [f'    <site name="a{k + 1}" pos="{_num(a)}" size="0.02" rgba="0.1 0.6 0.1 1"/>'
             for k, a in enumerate(robot.frame)]
    lines = head + sites + _body(robot, case) + ["  </worldbody>"] + _cables(robot, const)
    return "\n".join(lines + ["</mujoco>", ""])


def write_mjcf(robot: Robot, path: str | os.PathLike, case: Optional[Case] = None,
               timestep: Optional[float] = None) -> str:
    """Write :func:`mjcf_model` to ``path`` atomically; returns the text."""
    text = mjcf_model(robot, case, timestep)
    atomic_write([(os.fspath(path), lambda fh: fh.write(text))])
    return text
