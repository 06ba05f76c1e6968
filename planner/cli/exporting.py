"""``planner export``: a checked CSV written in another format
(:data:`planner.export.formats.FORMATS`)."""

from __future__ import annotations

import click

from ..files.atomic import Outputs
from ..errors import InfeasibleError, InputError
from ..files.targets import Target, csv_inputs, validate_outputs
from .group import Bounded, OutPath, csv_error, main, options


def _given(ctx, name) -> bool:
    return ctx.get_parameter_source(name) is not click.core.ParameterSource.DEFAULT


def format_options(func):
    """``--tolerance``, ``--side``, ``--topic`` and ``--frame-id``: the
    options of an export, shared by ``export`` and ``plan --format``."""
    func = click.option("--frame-id", "frame_id", default="",
                        help="ros2-*: the header's frame_id.")(func)
    func = click.option("--topic", default=None, help="ros2-*: the topic "
                        "(default /winch_trajectory_controller/joint_trajectory).")(func)
    func = click.option("--side", type=click.Choice(["drum", "motor"]), default="drum",
                        show_default=True, help="pvt, ros2-*: drum angles (theta_ij, "
                        "omega_ij) or motor angles (motor_angle_ij, motor_speed_ij).")(func)
    return click.option("--tolerance", type=Bounded(0, None, min_open=True), default=1e-5,
                        show_default=True, help="pvt: largest drum-angle error of the "
                        "table's cubic playback at any row of the CSV, rad.")(func)


#: What ``--format`` takes (the help of both commands).
FORMAT_HELP = ("csv (the CSV and its sidecar, unchanged), pvt (a (t, angle, speed) table per "
               "winch at adaptive segment times, docs/csv-format.md), ros2-mcap or ros2-bag "
               "(one JointTrajectory, docs/controllers.md).")


def requested_export(fmt, output, tolerance, side, topic, frame_id, output_key="--output"):
    """The :class:`~planner.export.formats.ExportRequest` of the command's
    options, checked before any work (an option given that the format does
    not take is bad input; ``output_key`` names the output's option)."""
    from ..export.formats import export_request
    ctx = click.get_current_context()
    names = ("tolerance", "side", "topic", "frame_id")
    return export_request(fmt, output, dict(zip(names, (tolerance, side, topic, frame_id))),
                          given=[n for n in names if _given(ctx, n)], output_key=output_key)


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("csv", type=click.Path(dir_okay=False))
@click.option("--format", "fmt", metavar="FORMAT", required=True, help=FORMAT_HELP)
@click.option("-o", "--output", "output", type=OutPath(), required=True,
              help="The file to write (a folder for ros2-bag); csv and pvt write a "
                   "sidecar OUTPUT.json too.")
@format_options
@options
def export(problem, csv, fmt, output, tolerance, side, topic, frame_id, out):
    """Write a CSV planned for a problem in another format.

    \b
    The CSV must match the problem (the columns of `planner check`, the
    verifier); a pvt table is played on the elastic gate (the damping range)
    before it is written, and refused (exit 1, nothing written) when it does
    not hold. Output paths are checked first: not the CSV, its sidecar or
    the problem file. planner plan --format FORMAT writes the same export
    beside the CSV it plans.
    Example:
      planner export problems/p2p_single_sec7.yaml p2p.csv --format pvt -o p2p.pvt.csv
    """
    from ..problem.problem import load_problem
    request = requested_export(fmt, output, tolerance, side, topic, frame_id)
    robot = load_problem(problem).robot
    target = Target(output, ("--output",), explicit=True)
    validate_outputs([target, target.sidecar()], inputs=csv_inputs(problem, csv))
    request.exporter.check_target(target)
    columns = _checked_columns(robot, csv)
    with Outputs() as outputs:
        outputs.folder(output)
        summary = request.write(robot, columns, output, csv=csv)
    say_exported(out, summary)
    return summary


def say_exported(out, summary: dict) -> None:
    """What an export wrote, and its message (the PVT table's points)."""
    out.say(f"wrote {summary['output']}" + (f" and {summary['sidecar']}"
                                            if summary.get("sidecar") else ""))
    if summary.get("message"):
        out.say(summary["message"])


def _checked_columns(robot, csv) -> dict:
    """The CSV's columns, once ``planner check``'s column and verifier checks
    pass (without its simulation: the export gates what it writes).  Columns
    that disagree with the problem's robot are bad input (exit 2), a motion
    the verifier refuses is infeasible (exit 1)."""
    from ..export.export import read_csv
    from ..simulate.csvcheck import check_csv
    try:
        result = check_csv(robot, csv, simulate=False)
        columns = read_csv(csv)
    except ValueError as exc:
        raise csv_error(exc, csv) from None
    if result.disagreements:
        raise InputError((), f"does not match the problem (planner check says more): column "
                         f"mismatch: {result.disagreements[0]}"
                         + (f" (and {len(result.disagreements) - 1} more)"
                            if len(result.disagreements) > 1 else ""), file=str(csv))
    if result.report is None or not result.report.feasible:
        bad = result.report.violations if result.report is not None else []
        raise InfeasibleError(f"{csv}: rejected, not exported: "
                              + (bad[0].describe() if bad else "the verifier refuses it"),
                              payload={"report": None if result.report is None
                                       else result.report.to_dict()})
    return columns

