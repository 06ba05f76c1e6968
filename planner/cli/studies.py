"""The study commands: ``sweep`` (a parameter grid) and ``reach`` (a
map of reachable points), both on Dask and resumable."""

from __future__ import annotations

import sys

import click

from ..files.atomic import Outputs, atomic_write
from ..errors import InputError
from ..files.targets import Target, validate_outputs, write_figure
from .group import OutPath, cluster_options, main, options


def _study_output(path, inputs, plot=None) -> str:
    """Check a study's table and plot paths (bad input before any case
    runs); the table's format, ``csv`` or ``parquet`` (which needs pyarrow)."""
    from ..studies.sweep import table_format
    targets = [Target(path, ("--output",), explicit=True)]
    if plot is not None:
        targets.append(Target(plot, ("--plot",), explicit=True))
    if path == "-":
        raise InputError(("--output",), "a study's table needs a file name (its cache "
                         "folder sits next to it)", path)
    validate_outputs(targets, inputs={**inputs, "the study's cache": path + ".cache"})
    fmt = table_format(path)
    if fmt == "parquet":
        from importlib.util import find_spec
        if find_spec("pyarrow") is None:
            raise InputError(("--output",), "writing Parquet needs pyarrow (pip install "
                             "'cspr-planner[studies]'); or give a .csv name", path)
    return fmt


def _say_rejected(cache, out) -> int:
    """Say once how many stored rows were not valid and ran again
    (:attr:`planner.studies.casecache.CaseCache.rejected`); their number."""
    if cache.rejected:
        out.say(cache.rejected_text())
    return len(cache.rejected)


def _write_study(path, fmt, columns, plot, draw) -> None:
    """The table and its picture, put in place together."""
    from ..studies.sweep import write_table
    with Outputs() as outputs:
        if plot is not None:
            outputs.folder(plot)
            write_figure(plot, draw)
        outputs.folder(path)
        atomic_write([(path, lambda fh: write_table(columns, fh, fmt))], binary=True)


@main.command()
@click.argument("sweep_file", metavar="SWEEP", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, type=OutPath(),
              help="The results table: .parquet (needs pyarrow) or .csv. Finished cases "
                   "are kept in OUTPUT.cache/, so a rerun resumes.")
@cluster_options
@click.option("--plot", type=OutPath(), default=None,
              help="Write a summary PNG: duration against each numeric parameter.")
@options
def sweep(sweep_file, output, scheduler, connect_timeout, workers, plot, out):
    """Plan every case of a parameter sweep, on Dask, resumably.

    \b
    SWEEP names a base problem and the keys to vary (a list of values or
    {from, to, num} each); the cases are their grid. Each case is planned
    as planner plan would (verified, gated on the elastic simulation) and
    gives one row: case (hash of the resolved problem), the parameters,
    status (feasible / infeasible / bad input), reason, duration, binding,
    blocking, the worst margin of each constraint, solve_time. A killed
    sweep run again resumes from OUTPUT.cache/.
    Example:
      planner sweep studies/radius_mass.yaml -o out/radius_mass.parquet
    """
    from ..studies.casecache import CaseCache
    from ..cluster import dask_client
    from ..studies.studyplots import plot_sweep
    from ..studies.sweep import load_sweep, run_cases, table
    spec = load_sweep(sweep_file)
    fmt = _study_output(output, {"the sweep file": sweep_file, "the base problem": spec.base},
                        plot)
    with CaseCache(output + ".cache", ("--output",)) as cache:
        with dask_client(scheduler, workers, connect_timeout) as client:
            rows = run_cases(spec.cases, cache, client, desc="sweep",
                             progress=not (out.quiet or out.as_json) and sys.stderr.isatty())
        rerun = _say_rejected(cache, out)
    columns = table(spec, rows)
    _write_study(output, fmt, columns, plot, lambda fh: plot_sweep(columns, spec.names, fh))
    counts = {s: columns["status"].count(s) for s in dict.fromkeys(columns["status"])}
    out.say(f"{len(spec.cases)} cases: " + ", ".join(f"{n} {s}" for s, n in counts.items())
            + f"; wrote {output}" + (f" and {plot}" if plot else ""))
    return {"sweep": sweep_file, "output": output, "cases": len(spec.cases),
            "statuses": counts, "plot": plot, "cache_rows_rerun": rerun}


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.option("--plane", default=None, metavar="z=H",
              help="The horizontal plane of the grid (default: the height of the start).")
@click.option("--step", type=float, default=0.1, show_default=True, help="Grid step, m.")
@click.option("--extent", default="2", show_default=True, metavar="X0,X1,Y0,Y1|R",
              help="The grid's x and y ranges in m, or a half-width R around the start.")
@click.option("-o", "--output", default="reach.csv", show_default=True, type=OutPath(),
              help="The table: x, y, z, reachable, duration, binding, blocking (.csv or "
                   ".parquet). Finished points are kept in OUTPUT.cache/.")
@cluster_options
@click.option("--plot", type=OutPath(), default=None,
              help="Write the map over the static workspace and the frame to this PNG.")
@click.option("--no-symmetry", is_flag=True,
              help="Plan every point, also the mirror images of planned ones across "
                   "the robot's plane of symmetry through the start.")
@options
def reach(problem, plane, step, extent, output, scheduler, connect_timeout, workers, plot,
          no_symmetry, out):
    """Map where a rest-to-rest min-time swing from the start can go and come back.

    \b
    For each grid point: a point-to-point motion from the problem's start
    (a point-to-point motion's start, else home) to the point, reached with
    zero velocity, and back to rest at the start, planned as planner plan
    would; the point is reachable when that motion is feasible. Each point
    starts from the plan of its neighbour one step nearer the start. Runs on
    Dask like planner sweep, outward from the start, resumable. A robot
    symmetric about a vertical plane through the start (x, y or a diagonal)
    has a symmetric map: the points on one side take their mirror images'
    rows.
    Example:
      planner reach problems/p2p_single_sec7.yaml --step 0.2 -o out/reach.csv --plot out/reach.png
    """
    from ..studies.casecache import CaseCache
    from ..cluster import dask_client
    from ..problem.problem import load_problem
    from ..studies.reach import (grid_points, parse_extent, parse_plane, reach_cases, reach_start,
                                 reach_table)
    from ..studies.studyplots import plot_reach
    from ..studies.sweep import run_cases
    from ..files.yamlio import load_yaml
    prob = load_problem(problem)
    start = reach_start(prob)
    z = float(start[2]) if plane is None else parse_plane(plane)
    points = grid_points(parse_extent(extent, start), step, z)
    fmt = _study_output(output, {"the problem file": problem}, plot)
    grid = reach_cases(load_yaml(problem).data, start, points, step, not no_symmetry)
    with CaseCache(output + ".cache", ("--output",)) as cache:
        with dask_client(scheduler, workers, connect_timeout) as client:
            rows = run_cases(grid.to_run(start), cache, client, desc="reach", warm_started=True,
                             progress=not (out.quiet or out.as_json) and sys.stderr.isatty())
        rerun = _say_rejected(cache, out)
    columns = reach_table(grid.cases, rows, grid.mirrors)
    _write_study(output, fmt, columns, plot,
                 lambda fh: plot_reach(prob.robot, columns, start, fh))
    count = sum(columns["reachable"])
    area = count * step * step
    mirrored = f", {len(grid.mirrors)} of them mirror images" if grid.mirrors else ""
    out.say(f"{count} of {len(points)} points reachable (about {area:.3g} m^2 at z = {z:g} m"
            f"{mirrored}); wrote {output}" + (f" and {plot}" if plot else ""))
    return {"problem": problem, "output": output, "points": len(points), "reachable": count,
            "mirrored": len(grid.mirrors),
            "mirror_normal": None if grid.normal is None else grid.normal.tolist(),
            "area_m2": area, "plot": plot, "cache_rows_rerun": rerun}
