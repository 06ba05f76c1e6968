"""The commands that play a controller CSV: ``simulate`` (one elastic
simulation), ``certify`` (a Monte-Carlo certificate on Dask) and
``animate``."""

from __future__ import annotations

import json
import math
import os
import sys

import click

from ..files import bounds
from ..files.atomic import Outputs, atomic_write
from ..errors import InfeasibleError, InputError
from ..files.targets import Target, validate_outputs, csv_inputs, write_plot
from ..files.userfile import read_bounded
from .group import Bounded, OutPath, cluster_options, csv_error, main, options, working


def _numbers(text, counts, option, unit, bound=bounds.MAX_LENGTH, positive=False):
    """Parse 'a,b,c' into floats; exactly one of ``counts`` values, each
    within +-``bound`` (and > 0 if ``positive``: the problem file's bounds
    of the key the option stands for), else exit 2."""
    if text is None:
        return None
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in counts or not all(math.isfinite(x) for x in values):
        want = " or ".join(str(c) for c in counts)
        raise InputError((option,), f"must be {want} comma-separated finite numbers ({unit})", text)
    if not all((0 < x if positive else -bound <= x) and x <= bound for x in values):
        rule = f"in (0, {bound:g}]" if positive else f"within +-{bound:g}"
        raise InputError((option,), f"each value must be {rule} {unit}, like the problem "
                         "file's key", text)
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
@click.option("--damping", type=Bounded(0, bounds.MAX_DAMPING), default=None,
              help="Damping ratio of the cable bounce mode (default: the robot file's "
                   "elasticity.damping).")
@click.option("--lag", type=Bounded(0, bounds.MAX_WINCH_LAG), default=None,
              help="First-order winch tracking lag, s (default none).")
@click.option("--mass", type=Bounded(bounds.MIN_MASS, bounds.MAX_MASS), default=None,
              help="The real platform mass, kg (default: the robot file's; the plan was "
                   "made for that).")
@click.option("--tolerance", type=Bounded(0, bounds.MAX_LENGTH, min_open=True),
              default=None, help="Largest tracking error accepted, m (default 0.01).")
@click.option("--plot", type=OutPath(), default=None,
              help="Write tracking error and roll/pitch/yaw over time to this PNG.")
@click.option("--engine", type=click.Choice(["builtin", "mujoco"]), default="builtin",
              show_default=True,
              help="builtin: this project's simulator; mujoco: the robot's MJCF model "
                   "(planner model --mjcf) in MuJoCo, a second judge (needs the "
                   "[mujoco] extra).")
@options
def simulate(problem, csv, com_offset, stiffness, length_error, damping, lag, mass, tolerance,
             plot, engine, out):
    """Play a CSV on a simulated robot: rigid platform, elastic unilateral cables.

    \b
    The winches follow the CSV's drum columns from the home assembly; the
    platform (6 DOF, centre of mass possibly off P) hangs on six springs that
    pull only when stretched. The first row may be at rest or moving.
    Exit 0 when every cable stays taut and the platform tracks the plan
    within the tolerance, 1 (saying when and which cable) otherwise.
    --engine mujoco plays the same CSV on the robot's MJCF model in MuJoCo
    (same exit codes and --json keys).
    Example:
      planner simulate problems/circle_sec7.yaml out/circle_sec7.csv --com-offset 0.01,0,0
    """
    from .. import simulate as sim
    if engine == "mujoco":
        from ..simulate.mujoco_engine import require_mujoco
        require_mujoco()            # exit 2 at once, saying what to install
    kwargs: dict = {"engine": engine}
    offset = _numbers(com_offset, (3,), "--com-offset", "m")
    if offset is not None:
        kwargs["com_offset"] = offset
    ea = _numbers(stiffness, (1, 6), "--stiffness", "N", bound=bounds.MAX_STIFFNESS, positive=True)
    if ea is not None:
        kwargs["stiffness"] = ea
    err = _numbers(length_error, (6,), "--length-error", "m")
    if err is not None:
        kwargs["length_error"] = err
    for name, value in (("damping", damping), ("lag", lag), ("mass", mass),
                        ("tolerance", tolerance)):
        if value is not None:
            kwargs[name] = value
    if plot is not None:
        validate_outputs([Target(plot, ("--plot",), explicit=True)],
                      inputs=csv_inputs(problem, csv))
    try:
        with working("simulating", not (out.quiet or out.as_json) and sys.stderr.isatty()):
            result = sim.simulate_csv(problem, csv, **kwargs)
    except ValueError as exc:
        raise csv_error(exc, csv) from None
    payload = result.summary()
    if plot is not None:
        write_plot(plot, lambda fh: sim.plot_simulation(result, fh))
        payload["plot"] = plot
    if not result.ok:
        raise InfeasibleError(result.message, payload=payload)
    out.say(result.message)
    return payload


#: Largest sidecar ``certify`` reads to add its certificate to, bytes.
MAX_SIDECAR_BYTES = 16 << 20
#: Most simulations one ``certify`` may ask for.
MAX_RUNS = 100_000


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("csv", type=click.Path(dir_okay=False))
@click.option("--runs", type=click.IntRange(1, MAX_RUNS), default=200, show_default=True,
              help="Elastic simulations, each with errors drawn from the problem's "
                   "uncertainty set.")
@click.option("--seed", type=click.IntRange(0, 2 ** 63 - 1), default=0, show_default=True,
              help="Seed of the draws: the same seed gives the same result on any cluster.")
@cluster_options
@click.option("--max-slack-probability", type=click.FloatRange(0, 1, min_open=True),
              default=0.01, show_default=True,
              help="Exit 0 only when no run goes slack and the 95 % upper bound on the "
                   "slack probability is below this.")
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="Write histograms of the smallest tension, tracking error and tilt.")
@options
def certify(problem, csv, runs, seed, scheduler, connect_timeout, workers,
            max_slack_probability, plot, out):
    """Monte-Carlo certificate of a CSV over the problem's uncertainty set.

    \b
    Plays the CSV on --runs elastic simulations whose mass, CoM offset, cable
    lengths, stiffness and winch lag are drawn from the problem file's
    uncertainty: block, in parallel on Dask, and reports how many went
    slack, a 95 % upper bound on the slack probability, quantiles of the
    smallest tension, tracking error and tilt, and the worst run's draw
    (replay it with planner simulate). The result goes into the CSV's
    sidecar as a certificate block. Exit 0 when no run went slack and the
    bound is below --max-slack-probability, 1 otherwise.
    Example:
      planner certify problems/circle_sec7.yaml out/circle_sec7.csv --runs 200 --seed 1
    """
    from ..export.export import read_csv
    from ..problem.problem import load_problem
    from ..simulate.robust import (Uncertainty, certify as run_certify, plot_certificate,
                                   simulate_draws)
    from ..files.bounds import MAX_SIMULATION_ROWS
    from ..simulate import refuse_long_csv
    prob = load_problem(problem)
    robot = prob.robot
    uncertainty = prob.uncertainty or Uncertainty()
    targets = [Target(plot, ("--plot",), explicit=True)] if plot is not None else []
    if targets:
        validate_outputs(targets, inputs=csv_inputs(problem, csv))
    try:
        refuse_long_csv(robot, csv, max_rows=MAX_SIMULATION_ROWS)
        rows = read_csv(csv)
        draw = dict(Uncertainty().draw(robot, 0, seed), damping=robot.elasticity.damping)
        nominal = simulate_draws(robot, rows, [draw])[0]
    except ValueError as exc:
        raise csv_error(exc, csv) from None
    sidecar = csv + ".json"
    cert = run_certify(robot, rows, uncertainty, runs, seed=seed, scheduler=scheduler,
                       workers=workers, connect_timeout=connect_timeout,
                       progress=not (out.quiet or out.as_json) and sys.stderr.isatty())
    payload = cert.to_dict()
    payload["passed"] = cert.passed(max_slack_probability)
    payload["max_slack_probability"] = max_slack_probability
    if plot is not None:
        write_plot(plot, lambda fh: plot_certificate(cert, fh))
        payload["plot"] = plot
    if os.path.isfile(sidecar):
        _add_certificate(sidecar, payload, prob.sha256)
    text = _certificate_text(cert, uncertainty, robot, nominal)
    if not payload["passed"]:
        raise InfeasibleError(text + f": not certified (needs no slack run and a bound below "
                              f"{max_slack_probability:g})", payload=payload)
    out.say(text + ": certified")
    return payload


def _add_certificate(sidecar: str, payload: dict, sha256: str) -> None:
    """The certificate ``payload`` written into the CSV's sidecar (when it
    reads as a JSON object), ``payload["sidecar"]`` set then."""
    from ..files.strictjson import json_safe
    try:
        data = json.loads(read_bounded(sidecar, MAX_SIDECAR_BYTES).decode("utf-8"))
    except (OSError, ValueError, RecursionError):
        data = None
    if isinstance(data, dict):
        data["certificate"] = dict(payload, problem_hash=f"sha256:{sha256}")
        text = json.dumps(json_safe(data), indent=2, allow_nan=False) + "\n"
        atomic_write([(sidecar, lambda fh: fh.write(text))])
        payload["sidecar"] = sidecar


def _certificate_text(cert, uncertainty, robot, nominal) -> str:
    """The certificate in one line: runs, slack runs, the bound, the smallest
    tension (and the nominal run's), the worst run."""
    low = cert.min_tension["min"]
    return (f"{cert.runs} runs over {uncertainty.describe(robot)}: {cert.slack_runs} with a slack "
            f"cable; slack probability <= {cert.slack_probability_upper95:.3g} (95 %); "
            f"smallest tension {'-' if low is None else format(low, '.3g')} N "
            f"(nominal {nominal['min_tension']:.3g} N); worst run {cert.worst['run']}")


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("csv", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "movie", type=OutPath(), required=True,
              help="The animation to write: .gif, .mp4 (needs ffmpeg) or .html.")
@click.option("--speed", type=float, default=1.0, show_default=True,
              help="Seconds of motion per second of animation (1: real time).")
@click.option("--fps", type=float, default=25.0, show_default=True,
              help="Frames per second; a frame every speed/fps seconds of motion.")
@options
def animate(problem, csv, movie, speed, fps, out):
    """Animate a CSV: the platform and its six cables over the static workspace.

    \b
    Each frame shows the CSV row nearest to its time, the time and the
    smallest and largest cable tension; real time by default. At most 2000
    frames: raise --speed or lower --fps for a longer motion. The output is
    checked like plan -o (not an input, not a folder, a device or a link)
    and written whole or not at all.
    Example:
      planner animate problems/circle_sec7.yaml out/circle_sec7.csv -o circle.gif
    """
    from ..plots import animate as anim
    from ..export.export import read_csv
    from ..problem.problem import load_problem
    target = Target(movie, ("--output",), explicit=True)
    if movie == "-":
        raise target.error("an animation cannot go to stdout: give a file name")
    try:
        anim.validate_format(movie)
    except InputError as err:
        raise target.error(err.message) from None
    validate_outputs([target], inputs=csv_inputs(problem, csv))
    robot = load_problem(problem).robot
    try:
        rows = read_csv(csv, required=anim.ROW_COLUMNS)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError((), str(exc)) from None
    try:
        frames = len(anim.frame_rows(rows["t"], fps=fps, speed=speed))
    except InputError as err:
        raise InputError((f"--{err.key[0]}",), err.message, err.value) from None
    with working("animating", not (out.quiet or out.as_json) and sys.stderr.isatty()):
        with Outputs() as outputs:
            outputs.folder(movie)
            anim.save(anim.animation(robot, rows, fps=fps, speed=speed), movie)
    out.say(f"wrote {movie}: {frames} frames at {fps:g} frames/s, speed x{speed:g}")
    return {"animation": movie, "frames": frames, "fps": fps, "speed": speed}
