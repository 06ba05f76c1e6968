"""The commands about one problem file: ``validate``, ``init``,
``workspace``, ``plan`` (over :func:`planner.export.planfiles.plan_to_files`) and
``check`` (a CSV against the problem's robot)."""

from __future__ import annotations

import sys
from importlib import resources

import click

from ..errors import InfeasibleError, InputError
from ..files.targets import Target, validate_outputs, write_plot
from .exporting import FORMAT_HELP, format_options, requested_export, say_exported
from .group import EXIT_BAD_INPUT, Output, OutPath, csv_error, main, options


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@options
def validate(problem, out):
    """Check a problem file without planning.

    \b
    Example:
      planner validate problems/circle_sec7.yaml
    """
    from ..problem.problem import load_problem
    prob = load_problem(problem)
    robot = prob.robot
    kind = "special (constant tension ratios, Sec. 4)" if robot.special else "general"
    out.say(f"{problem}: valid. Robot: {kind} layout, {robot.mass:g} kg; "
            f"motion: {prob.motion.type}.")
    return {"valid": True, "special": robot.special, "motion": prob.motion.type}


@main.command()
@click.option("--layout", type=click.Choice(["sec7", "general"]), default="sec7",
              show_default=True, help="The robot: the Sec. 7 layout or a general one.")
@click.option("--motion", type=click.Choice(["periodic", "point-to-point", "path"]),
              default="periodic", show_default=True, help="The kind of motion.")
@click.option("--example", metavar="NAME", default=None,
              help="Print the example problem file NAME instead (see --list).")
@click.option("--list", "list_examples", is_flag=True,
              help="List the example problem files, one name a line with what it shows.")
@click.pass_context
def init(ctx, layout, motion, example, list_examples):
    """Print a commented starting problem file, or one of the examples.

    \b
    Example:
      planner init --layout sec7 --motion periodic > circle.yaml
      planner init --list
      planner init --example p2p_single_sec7 > p2p.yaml
    """
    from ..problem.shipped import example_names, example_summary, example_text
    try:
        if example is not None or list_examples:
            given = [f"--{name}" for name in ("layout", "motion")
                     if ctx.get_parameter_source(name) is not click.core.ParameterSource.DEFAULT]
            if example is not None and list_examples:
                given.append("--example")
            if given:
                option = "--list" if list_examples else "--example"
                raise InputError((option,), f"takes no {' or '.join(given)}: the examples "
                                 "are whole problem files")
        if list_examples:
            names = example_names()
            width = max(map(len, names))
            click.echo("\n".join(f"{n:<{width}}  {example_summary(n)}" for n in names))
            return
        if example is not None:
            click.echo(example_text(example), nl=False)
            return
    except InputError as err:
        Output(False, False).fail(str(err), EXIT_BAD_INPUT, {})
    base = resources.files("planner") / "templates"
    robot = (base / f"robot_{layout}.yaml").read_text(encoding="utf-8")
    name = f"motion_{motion.replace('-', '_')}_{layout}.yaml"
    motion_text = (base / name).read_text(encoding="utf-8")
    click.echo(robot.rstrip("\n") + "\n\n" + motion_text, nl=False)


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.option("--plot", type=OutPath(), default=None,
              help="Write a 3D picture of the workspaces to this PNG.")
@options
def workspace(problem, plot, out):
    """Describe the workspaces and singularity loci of a problem's robot.

    \b
    Prints plane Pi, the static workspace (the prism of Sec. 4 for a special
    layout, a sampled volume otherwise), the quadric Sigma and the home pose.
    Example:
      planner workspace problems/circle_sec7.yaml --plot ws.png
    """
    from ..problem.problem import load_problem
    from ..robot import workspace as ws
    robot = load_problem(problem).robot
    if plot is not None:
        validate_outputs([Target(plot, ("--plot",), explicit=True)],
                      inputs={"the problem file": problem})
    info = ws.describe(robot)
    for line in ws.describe_lines(info):
        out.say(line)
    if plot is not None:
        from ..plots import plot_workspace
        write_plot(plot, lambda fh: plot_workspace(robot, fh))
        out.say(f"wrote {plot}")
        info["plot"] = plot
    return info


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "csv", type=OutPath(), default=None,
              help="Where to write the CSV, '-' for stdout (then no sidecar and the "
                   "report goes to stderr). Default: output.csv of the problem file, "
                   "else out/<problem name>.csv.")
@click.option("--plot", type=OutPath(), default=None,
              help="Also write a picture of the plan to this PNG.")
@click.option("--force", is_flag=True,
              help="Write the CSV even when the verifier or the elastic simulation rejects "
                   "it (marked infeasible in the sidecar). Never play such a file on a robot.")
@click.option("--no-simulate", "no_simulate", is_flag=True,
              help="Skip the elastic simulation before writing (the sidecar says the plan "
                   "is not proven on elastic cables).")
@click.option("--format", "fmt", metavar="FORMAT", default="csv", show_default=True,
              help="Also export the CSV in this format, as planner export does: "
                   + FORMAT_HELP)
@click.option("--export-output", "export_output", type=OutPath(), default=None,
              help="Where --format writes (a folder for ros2-bag). Default: beside the CSV, "
                   "its name less .csv then .pvt.csv, .mcap or _bag.")
@format_options
@options
def plan(problem, csv, plot, force, no_simulate, fmt, export_output, tolerance, side, topic,
         frame_id, out):
    """Plan the motion of a problem, verify it, export the winch angles.

    \b
    Writes the CSV the controller plays (rows at t = k / rate) and its JSON
    sidecar, and the picture if asked, all put in place together; exit 1,
    writing nothing, when the motion is infeasible: on rigid cables (the
    verifier) or on elastic ones (the nominal elastic simulation drops a
    tension below half of tau_min or strays 2 mm). Output paths are checked
    before planning: not the problem file, not each other, not a folder, a
    device, a FIFO, a socket or a symbolic link; a missing last folder
    (out/) is made. --format pvt, ros2-mcap or ros2-bag also writes the
    export of planner export, put in place with the CSV: when the export is
    refused (a PVT table the elastic gate refuses) nothing is written (exit 1).
    Example:
      planner plan problems/circle_sec7.yaml -o circle.csv --plot circle.png
      planner plan problems/p2p_single_sec7.yaml -o p2p.csv --format pvt
    """
    from ..export.planfiles import plan_to_files
    if csv == "-" and out.as_json:
        raise InputError(("--output",), "the CSV goes to stdout, which --json uses too: "
                         "give -o FILE, or leave out --json", csv)
    export = _requested(fmt, export_output, tolerance, side, topic, frame_id)
    out.to_stderr = csv == "-"
    try:
        files = plan_to_files(problem, csv, plot, force, simulate=not no_simulate,
                              progress=not (out.quiet or out.as_json) and sys.stderr.isatty(),
                              on_solved=lambda result: out.say(result.message), export=export)
    except InfeasibleError as exc:
        payload = _plan_payload(problem, exc.result)
        if exc.gate is not None:
            payload["simulation"] = exc.gate.summary.to_dict()
        payload.update(exc.payload)
        raise InfeasibleError(str(exc), payload=payload) from None
    report, simulated = files.report, files.report.simulation
    _say_written(out, files)
    payload = _plan_payload(problem, files.result)
    payload.update(csv=files.csv, sidecar=files.sidecar)
    payload.update(report=report.to_dict(), simulation=simulated)
    if files.plot:
        out.say(f"wrote {files.plot}")
        payload["plot"] = files.plot
    if files.export is not None:
        say_exported(out, files.export)
        payload["export"] = files.export
    if not report.feasible:
        raise InfeasibleError("written with --force, but infeasible: "
                              + report.violations[0].describe(), payload=payload)
    if simulated is not None and not simulated["ok"]:
        raise InfeasibleError("written with --force, but " + simulated["message"],
                              payload=payload)
    return payload


def _say_written(out, files) -> None:
    """What ``plan`` verified, simulated and wrote (the CSV and its sidecar)."""
    report, simulated = files.report, files.report.simulation
    if not report.feasible:
        out.say("WARNING: written with --force although infeasible:\n" + report.summary())
    else:
        out.say(report.summary())
    if simulated is None:
        out.say("not simulated on elastic cables (--no-simulate)")
    else:
        out.say(("" if simulated["ok"] else "WARNING: written with --force although the ")
                + simulated["message"])
    if files.sidecar is None:
        out.say("wrote the CSV to stdout; no sidecar (it needs a file: -o FILE)")
    else:
        out.say(f"wrote {files.csv} and {files.sidecar}")


def _requested(fmt, export_output, tolerance, side, topic, frame_id):
    """The export ``plan`` writes beside its CSV (None for ``--format csv``,
    the CSV itself), checked before planning like ``planner export``'s."""
    request = requested_export(fmt, export_output, tolerance, side, topic, frame_id,
                               output_key="--export-output")
    if request.exporter.name != "csv":
        return request
    if export_output is not None:
        raise InputError(("--export-output",), "is for --format pvt, ros2-mcap or ros2-bag: "
                         "--format csv is the CSV itself, written to -o", export_output)
    return None


def _plan_payload(problem, result) -> dict:
    """The JSON keys of ``plan`` that the plan alone gives."""
    payload = {"problem": problem, "success": result.success, "message": result.message,
               "details": result.details.to_dict()}
    if result.report is not None:
        payload["report"] = result.report.to_dict()
    return payload


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("csv", type=click.Path(dir_okay=False))
@click.option("--no-simulate", "no_simulate", is_flag=True,
              help="Skip the elastic simulation of the CSV.")
@options
def check(problem, csv, no_simulate, out):
    """Check a controller CSV against a problem's robot.

    \b
    The columns must agree with each other (velocity and acceleration are the
    derivatives of position; cable lengths, drum angles and tensions follow
    from them; forward kinematics of the lengths gives back the positions)
    and the verifier must pass the motion, and the nominal elastic
    simulation must keep every tension above half of tau_min and track the
    plan within 2 mm. Exit 1 says what fails.
    Example:
      planner check problems/circle_sec7.yaml out/circle_sec7.csv
    """
    from ..simulate.csvcheck import check_csv
    from ..problem.problem import load_problem
    robot = load_problem(problem).robot
    try:
        result = check_csv(robot, csv, simulate=not no_simulate)
    except ValueError as exc:
        raise csv_error(exc, csv) from None
    payload = {"csv": csv, "consistent": not result.disagreements,
               "disagreements": result.disagreements,
               "report": None if result.report is None else result.report.to_dict(),
               "simulation": None if result.simulation is None
               else result.simulation.summary.to_dict()}
    if not result.ok:
        lines = [f"{csv}: rejected"] + [f"  column mismatch: {d}" for d in result.disagreements]
        if result.report is not None and not result.report.feasible:
            lines += ["  " + c.describe() for c in result.report.violations]
        if result.simulation is not None and not result.simulation.ok:
            lines.append("  " + result.simulation.message)
        raise InfeasibleError("\n".join(lines), payload=payload)
    out.say(f"{csv}: columns consistent; " + result.report.summary())
    out.say(result.simulation.message if result.simulation is not None
            else "not simulated on elastic cables (--no-simulate)")
    return payload
