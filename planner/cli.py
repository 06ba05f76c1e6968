"""The ``planner`` command, thin over the library.

Exit codes: 0 done and feasible; 1 the motion (or CSV) is infeasible, with
the constraint, cable and time; 2 bad input, one line naming the file, key
and value.  Built with click (maintained, composable commands, ``--help``
for free, the same exit code 2 for usage errors).
"""

from __future__ import annotations

import functools
import json
import math
import sys
from importlib import resources

import click

from .errors import InputError

EXIT_INFEASIBLE = 1
EXIT_BAD_INPUT = 2


class Infeasible(Exception):
    """Raised by a command to exit with code 1 after printing ``message``."""

    def __init__(self, message: str, payload: dict | None = None):
        super().__init__(message)
        self.payload = payload or {}


def _options(func):
    """--quiet and --json for every command, and the error-to-exit-code mapping."""

    @click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
    @functools.wraps(func)
    def wrapper(*args, quiet=False, as_json=False, **kwargs):
        out = _Output(quiet, as_json)
        try:
            payload = func(*args, out=out, **kwargs) or {}
        except InputError as err:
            out.fail(str(err), EXIT_BAD_INPUT, {"error": str(err), "exit": EXIT_BAD_INPUT})
        except OSError as exc:               # a file we could not read or write
            name = f"{exc.filename}: " if exc.filename else ""
            text = f"{name}{exc.strerror or exc}"
            out.fail(text, EXIT_BAD_INPUT, {"error": text, "exit": EXIT_BAD_INPUT})
        except Infeasible as exc:
            out.fail(str(exc), EXIT_INFEASIBLE,
                     {"error": str(exc), "exit": EXIT_INFEASIBLE, **exc.payload})
        out.done(payload)

    return wrapper


class _Output:
    """Where a command's words go: text on stdout, JSON, or nothing."""

    def __init__(self, quiet: bool, as_json: bool):
        self.quiet, self.as_json = quiet, as_json

    def say(self, text: str) -> None:
        if not self.quiet and not self.as_json:
            click.echo(text)

    def done(self, payload: dict) -> None:
        if self.as_json:
            click.echo(json.dumps({"exit": 0, **payload}, indent=2, default=_jsonable))

    def fail(self, message: str, code: int, payload: dict) -> None:
        if self.as_json:
            click.echo(json.dumps(payload, indent=2, default=_jsonable))
        click.echo(f"planner: {message}", err=True)
        sys.exit(code)


def _jsonable(x):
    import numpy as np
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="planner")
def main():
    """Plan dynamically feasible trajectories for cable-suspended parallel
    robots with three cable parallelograms (Mottola, Gosselin, Carricato 2019).

    \b
    Exit codes: 0 done and feasible, 1 infeasible, 2 bad input.
    Start with:  planner init > problem.yaml && planner validate problem.yaml
    """


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@_options
def validate(problem, out):
    """Check a problem file without planning.

    \b
    Example:
      planner validate problems/circle_sec7.yaml
    """
    from .problem import load_problem
    prob = load_problem(problem)
    robot = prob.robot
    kind = "special (constant tension ratios, Sec. 4)" if robot.special else "general"
    out.say(f"{problem}: valid. Robot: {kind} layout, {robot.mass:g} kg; "
            f"motion: {prob.motion.type}.")
    return {"file": problem, "valid": True, "special": robot.special,
            "motion": prob.motion.type}


@main.command()
@click.option("--layout", type=click.Choice(["sec7", "general"]), default="sec7",
              show_default=True, help="The robot: the Sec. 7 layout or a general one.")
@click.option("--motion", type=click.Choice(["periodic", "point-to-point", "path"]),
              default="periodic", show_default=True, help="The kind of motion.")
def init(layout, motion):
    """Print a commented starting problem file.

    \b
    Example:
      planner init --layout sec7 --motion periodic > circle.yaml
    """
    base = resources.files("planner") / "templates"
    robot = (base / f"robot_{layout}.yaml").read_text(encoding="utf-8")
    motion_text = (base / f"motion_{motion.replace('-', '_')}_{layout}.yaml").read_text(encoding="utf-8")
    click.echo(robot.rstrip("\n") + "\n\n" + motion_text, nl=False)


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="Write a 3D picture of the workspaces to this PNG.")
@_options
def workspace(problem, plot, out):
    """Describe the workspaces and singularity loci of a problem's robot.

    \b
    Prints plane Pi, the static workspace (the prism of Sec. 4 for a special
    layout, a sampled volume otherwise), the quadric Sigma and the home pose.
    Example:
      planner workspace problems/circle_sec7.yaml --plot ws.png
    """
    from .problem import load_problem
    from . import workspace as ws
    robot = load_problem(problem).robot
    info = ws.describe(robot)
    for line in ws.describe_lines(info):
        out.say(line)
    if plot:
        from .plots import plot_workspace
        _write_figure(plot, lambda fh: plot_workspace(robot, fh))
        out.say(f"wrote {plot}")
        info["plot"] = plot
    return info


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "csv", type=click.Path(), default=None,
              help="Where to write the CSV (default: output.csv of the problem file, "
                   "else out/<problem name>.csv).")
@click.option("--plot", type=click.Path(), default=None,
              help="Also write a picture of the plan to this PNG.")
@click.option("--force", is_flag=True,
              help="Write the CSV even when the verifier or the elastic simulation rejects "
                   "it (marked infeasible in the sidecar). Never play such a file on a robot.")
@click.option("--no-simulate", "no_simulate", is_flag=True,
              help="Skip the elastic simulation before writing (the sidecar says the plan "
                   "is not proven on elastic cables).")
@_options
def plan(problem, csv, plot, force, no_simulate, out):
    """Plan the motion of a problem, verify it, export the winch angles.

    \b
    Writes the CSV the controller plays (rows at t = k / rate) and its JSON
    sidecar; exit 1, writing nothing, when the motion is infeasible: on
    rigid cables (the verifier) or on elastic ones (the nominal elastic
    simulation drops a tension below half of tau_min or strays 2 mm).
    Example:
      planner plan problems/circle_sec7.yaml -o circle.csv --plot circle.png
    """
    import os
    from pathlib import Path
    from .export import InfeasibleError, SimulationError, export_csv
    from .problem import load_problem
    from .solve import solve
    prob = load_problem(problem)
    csv = csv or prob.output.csv or os.path.join("out", Path(problem).stem + ".csv")
    plot = plot or prob.output.plot
    if prob.robot.winch is None:
        raise InputError(("robot", "winch"), "is required to export winch angles: give at "
                         "least drum_radius", file=problem)
    for target, key in ((csv, "--output"), (csv + ".json", "--output"), (plot, "--plot")):
        _check_target(target, key)
    result = solve(prob, progress=not (out.quiet or out.as_json) and sys.stderr.isatty(),
                   simulate=not no_simulate)
    if result.success and result.trajectory.duration * prob.output.rate > MAX_ROWS:
        raise InputError(("output", "rate"), f"the motion lasts {result.trajectory.duration:.1f} s: "
                         f"at this rate the CSV would have more than {MAX_ROWS:.0e} rows",
                         prob.output.rate, file=problem)
    payload = {"problem": problem, "success": result.success, "message": result.message,
               "details": result.details}
    if result.report is not None:
        payload["report"] = result.report.to_dict()
    if not result.success and not (force and result.trajectory is not None):
        raise Infeasible(_infeasible_text(result), payload)
    out.say(result.message)
    Path(csv).parent.mkdir(parents=True, exist_ok=True)
    try:
        report = export_csv(prob.robot, result.trajectory, csv, rate=prob.output.rate,
                            problem_hash=f"sha256:{prob.sha256}", force=force, source=problem,
                            simulate=not no_simulate)
    except InfeasibleError as exc:
        raise Infeasible(f"the exporter's check rejects the trajectory: "
                         f"{exc.report.violations[0].describe()}", payload) from None
    except SimulationError as exc:
        payload["simulation"] = exc.gate.summary
        raise Infeasible(str(exc), payload) from None
    except ValueError as exc:                # not at rest at the ends, or outside the SEW
        raise Infeasible(f"the exporter refuses the trajectory: {exc}", payload) from None
    simulated = report.simulation
    if not report.feasible:
        out.say("WARNING: written with --force although infeasible:\n" + report.summary())
    else:
        out.say(report.summary())
    if simulated is None:
        out.say("not simulated on elastic cables (--no-simulate)")
    else:
        out.say(("" if simulated["ok"] else "WARNING: written with --force although the ")
                + simulated["message"])
    out.say(f"wrote {csv} and {csv}.json")
    payload.update(csv=csv, sidecar=csv + ".json", report=report.to_dict(),
                   simulation=simulated)
    if plot:
        from .plots import plot_plan
        samples = result.trajectory.sample(prob.output.rate)
        Path(plot).parent.mkdir(parents=True, exist_ok=True)
        _write_figure(plot, lambda fh: plot_plan(prob.robot, samples, fh,
                                                 title=Path(problem).name))
        out.say(f"wrote {plot}")
        payload["plot"] = plot
    if not report.feasible:
        raise Infeasible("written with --force, but infeasible: "
                         + report.violations[0].describe(), payload)
    if simulated is not None and not simulated["ok"]:
        raise Infeasible("written with --force, but " + simulated["message"], payload)
    return payload


#: Largest CSV `plan` writes, rows.
MAX_ROWS = 2e7


def _check_target(path, key) -> None:
    """Bad input (exit 2) when a file cannot be written at ``path``: it is a
    folder, or its folder is a file.  Checked before planning, so that
    nothing is half-written afterwards."""
    import os
    if path is None:
        return
    if os.path.isdir(path):
        raise InputError((key,), "is a folder, not a file", path)
    parent = os.path.dirname(os.path.abspath(path))
    while parent and not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if parent and not os.path.isdir(parent):
        raise InputError((key,), f"{parent} is a file, not a folder", path)


def _infeasible_text(result) -> str:
    """The message for an infeasible plan: the reason and the first violation."""
    text = result.message
    if result.report is not None and not result.report.feasible:
        first = result.report.violations[0].describe()
        if first not in text:
            text += "\n  " + first
    return text


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("csv", type=click.Path(dir_okay=False))
@click.option("--no-simulate", "no_simulate", is_flag=True,
              help="Skip the elastic simulation of the CSV.")
@_options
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
    from .csvcheck import check_csv
    from .problem import load_problem
    robot = load_problem(problem).robot
    try:
        result = check_csv(robot, csv, simulate=not no_simulate)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError((), str(exc)) from None
    payload = {"csv": csv, "consistent": not result.disagreements,
               "disagreements": result.disagreements,
               "report": None if result.report is None else result.report.to_dict(),
               "simulation": None if result.simulation is None else result.simulation.summary}
    if not result.ok:
        lines = [f"{csv}: rejected"] + [f"  column mismatch: {d}" for d in result.disagreements]
        if result.report is not None and not result.report.feasible:
            lines += ["  " + c.describe() for c in result.report.violations]
        if result.simulation is not None and not result.simulation.ok:
            lines.append("  " + result.simulation.message)
        raise Infeasible("\n".join(lines), payload)
    out.say(f"{csv}: columns consistent; " + result.report.summary())
    out.say(result.simulation.message if result.simulation is not None
            else "not simulated on elastic cables (--no-simulate)")
    return payload


def _numbers(text, counts, option, unit):
    """Parse 'a,b,c' into floats; exactly one of ``counts`` values, else exit 2."""
    if text is None:
        return None
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in counts or not all(math.isfinite(x) for x in values):
        want = " or ".join(str(c) for c in counts)
        raise InputError((option,), f"must be {want} comma-separated finite numbers ({unit})", text)
    return values[0] if len(values) == 1 else values


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("csv", type=click.Path(dir_okay=False))
@click.option("--com-offset", default=None, metavar="DX,DY,DZ",
              help="Real centre of mass minus P, m (default: the robot file's com_offset).")
@click.option("--stiffness", default=None, metavar="EA[,EA2..EA6]",
              help="Cable axial stiffness EA, N: one value or six (default: the robot "
                   "file's elasticity.stiffness; another value is a model error).")
@click.option("--length-error", default=None, metavar="E1,..,E6",
              help="Per-cable length error added to the commanded lengths, m.")
@click.option("--damping", type=float, default=None,
              help="Damping ratio of the cable bounce mode (default: the robot file's "
                   "elasticity.damping).")
@click.option("--lag", type=float, default=None,
              help="First-order winch tracking lag, s (default none).")
@click.option("--tolerance", type=float, default=None,
              help="Largest tracking error accepted, m (default 0.01).")
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="Write tracking error and roll/pitch/yaw over time to this PNG.")
@_options
def simulate(problem, csv, com_offset, stiffness, length_error, damping, lag, tolerance,
             plot, out):
    """Play a CSV on a simulated robot: rigid platform, elastic unilateral cables.

    \b
    The winches follow the CSV's drum columns from the home assembly; the
    platform (6 DOF, centre of mass possibly off P) hangs on six springs that
    pull only when stretched. The first row may be at rest or moving.
    Exit 0 when every cable stays taut and the platform tracks the plan
    within the tolerance, 1 (saying when and which cable) otherwise.
    Example:
      planner simulate problems/circle_sec7.yaml out/circle_sec7.csv --com-offset 0.01,0,0
    """
    from . import simulate as sim
    kwargs = {}
    offset = _numbers(com_offset, (3,), "--com-offset", "m")
    if offset is not None:
        kwargs["com_offset"] = offset
    ea = _numbers(stiffness, (1, 6), "--stiffness", "N")
    if ea is not None:
        kwargs["stiffness"] = ea
    err = _numbers(length_error, (6,), "--length-error", "m")
    if err is not None:
        kwargs["length_error"] = err
    for name, value in (("damping", damping), ("lag", lag), ("tolerance", tolerance)):
        if value is not None:
            kwargs[name] = value
    try:
        with _working("simulating", not (out.quiet or out.as_json) and sys.stderr.isatty()):
            result = sim.simulate_csv(problem, csv, **kwargs)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError((), str(exc)) from None
    payload = result.summary()
    if plot:
        _write_figure(plot, lambda fh: sim.plot_simulation(result, fh))
        payload["plot"] = plot
    if not result.ok:
        raise Infeasible(result.message, payload)
    out.say(result.message)
    return payload


class _working:
    """An elapsed-time bar on the terminal while a long call runs (tqdm,
    refreshed from a background thread); nothing when ``enabled`` is False."""

    def __init__(self, what: str, enabled: bool):
        self.what, self.enabled = what, enabled

    def __enter__(self):
        if self.enabled:
            import threading
            from tqdm import tqdm
            self.bar = tqdm(desc=self.what, bar_format="{desc}: {elapsed}", leave=False)
            self.stop = threading.Event()
            self.thread = threading.Thread(target=self._tick, daemon=True)
            self.thread.start()
        return self

    def _tick(self):
        while not self.stop.wait(0.2):
            self.bar.refresh()

    def __exit__(self, *exc):
        if self.enabled:
            self.stop.set()
            self.thread.join()
            self.bar.close()
        return False


def _write_figure(path, draw) -> None:
    """Write a PNG all at once (:func:`planner.export._atomic_write`):
    ``draw(fh)`` draws into a binary file beside ``path``, renamed when done."""
    import os
    from .export import _atomic_write
    if not os.path.isdir(os.path.dirname(os.path.abspath(path))):
        raise InputError(("--plot",), "the folder does not exist", path)
    _atomic_write([(path, draw)], binary=True)


if __name__ == "__main__":   # pragma: no cover
    main()
