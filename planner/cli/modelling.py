"""``planner model``: the robot of a problem file as a model for another
tool (``--mjcf``: MuJoCo, :mod:`planner.export.mjcf`)."""

from __future__ import annotations

from ..errors import InputError
from ..files.atomic import Outputs
from ..files.targets import Target, validate_outputs
from .group import OutPath, main, options

import click


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.option("--mjcf", type=OutPath(), required=True, metavar="OUT.xml",
              help="Write the robot as an MJCF model (MuJoCo): the platform body, the frame "
                   "and platform sites, six spatial cable tendons, the winch actuators.")
@options
def model(problem, mjcf, out):
    """Write the robot of a problem file as a model for a physics engine.

    \b
    The MJCF model opens in MuJoCo's viewer (python -m mujoco.viewer
    --mjcf OUT.xml): the platform hangs at home on its six cables, each a
    spatial tendon with the robot file's stiffness and damping; the winch
    actuators pay cable out (m). It needs nothing from MuJoCo to be written;
    planner simulate --engine mujoco plays a CSV on it.
    Example:
      planner model problems/circle_sec7.yaml --mjcf circle_sec7.xml
    """
    from ..export.mjcf import write_mjcf
    from ..problem.problem import load_problem
    if mjcf == "-":
        raise InputError(("--mjcf",), "the model goes to a file: give a file name "
                         "(./- for a file named -)", mjcf)
    validate_outputs([Target(mjcf, ("--mjcf",), explicit=True)],
                     inputs={"the problem file": problem})
    robot = load_problem(problem).robot
    try:
        with Outputs() as outputs:
            outputs.folder(mjcf)
            write_mjcf(robot, mjcf)
    except ValueError as exc:          # a robot that cannot be assembled at home
        raise InputError(("robot",), str(exc), file=problem) from None
    out.say(f"wrote {mjcf}: MJCF model of the robot (6 cables, mass {robot.mass:g} kg)")
    return {"mjcf": mjcf, "mass": robot.mass, "tendons": 6, "actuators": 6}
