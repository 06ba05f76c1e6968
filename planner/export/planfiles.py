"""A problem file planned into its files: the CSV, its sidecar and the picture.

:func:`plan_to_files` is what ``planner plan`` does beyond parsing its
options and reporting: the default CSV path, the output paths checked
before any work (:func:`planner.files.targets.validate_outputs`), the winch the
export needs, :func:`planner.solve.solve`, the bound :data:`MAX_ROWS` on the
CSV, the ``force`` rule, and the picture, CSV and sidecar put in place
together (:class:`planner.files.atomic.Outputs`) or not at all -- with the
export of the CSV in another format when one is asked for (``planner plan
--format``, :class:`planner.export.formats.ExportRequest`): a refused
export (a PVT table that the elastic gate refuses) writes nothing at all.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Optional

from .. import plots
from ..files.atomic import Outputs
from ..errors import InfeasibleError, InputError
from .export import export_csv, read_csv
from ..problem.problem import load_problem
from ..feasibility.result import Result
from ..files.targets import Target, validate_outputs, write_figure
from ..feasibility.verify import Report

if TYPE_CHECKING:
    from .formats import ExportRequest

#: Largest CSV `plan` writes, rows.
MAX_ROWS = 2e7


@dataclass
class PlanFiles:
    """What :func:`plan_to_files` wrote.

    Attributes
    ----------
    result : planner.feasibility.result.Result
        The planner's result (``message``, ``details``, ``trajectory``).
    report : planner.feasibility.verify.Report
        The exporter's verification of the written motion; its
        ``simulation`` is the elastic gate's summary (None when not
        simulated).
    csv : str
        The CSV written, ``"-"`` for stdout.
    sidecar : str or None
        ``<csv>.json``; None for stdout.
    plot : str or None
        The picture written, if any.
    export : dict or None
        The summary of the export written beside the CSV (its ``format``,
        ``output``, ``sidecar``...: :data:`planner.export.formats.FORMATS`),
        if one was asked for.
    """

    result: Result
    report: Report
    csv: str
    sidecar: Optional[str]
    plot: Optional[str]
    export: Optional[dict] = None

    @property
    def feasible(self) -> bool:
        """Whether the written motion passed the verifier and the elastic gate
        (False only with ``force``)."""
        simulated = self.report.simulation
        return self.report.feasible and (simulated is None or bool(simulated["ok"]))


def plan_to_files(problem, csv=None, plot=None, force: bool = False, *, simulate: bool = True,
                  progress: bool = False, on_solved=None,
                  export: Optional[ExportRequest] = None) -> PlanFiles:
    """Plan a problem file, verify the plan, write its CSV, sidecar and picture.

    Parameters
    ----------
    problem : str or os.PathLike
        The problem file (YAML).
    csv : str, optional
        The CSV to write; ``"-"`` for stdout (no sidecar).  Default: the file's
        ``output.csv``, else ``out/<problem name>.csv`` (``out`` made if missing).
    plot : str, optional
        A PNG picture of the plan; default the file's ``output.plot``, if any.
    force : bool
        Write even when the verifier or the elastic simulation rejects the
        motion (``"forced": true`` in the sidecar).  Never play such a file.
    simulate, progress : bool
        Smooth and gate the plan for elastic cables (:func:`planner.solve.solve`);
        progress bars on stderr while planning.
    on_solved : callable, optional
        Called with the planner's Result before any file is written.
    export : planner.export.formats.ExportRequest, optional
        Also write the CSV in this format, to its ``output`` or beside the
        CSV (:meth:`~planner.export.formats.Exporter.beside`), put in place
        with the other files or none; not with ``force`` nor ``"-"``.

    Returns
    -------
    PlanFiles

    Raises
    ------
    planner.errors.InputError
        Bad input, before any planning: the problem file, a robot without a
        winch, an output path that cannot be written without harm (the
        problem file, a folder, a device, a FIFO, a link, one output twice...),
        named by the option given here (``--output``, ``--plot``,
        ``--export-output``) or the file's key; after planning, a CSV over
        :data:`MAX_ROWS` rows (``output.rate``), a picture not drawn (``--plot``).
    planner.InfeasibleError
        The motion is infeasible (without ``force``), or the exporter or the
        export refuses it; nothing is written (``result``: the planner's;
        ``gate``: the elastic gate's; ``payload["export"]``: the export's).
    OSError
        A file that cannot be read or written, naming it; nothing half-written.
    """
    prob = load_problem(problem)
    to_stdout = csv == "-"
    csv_target, plot_target, export_target = _checked_targets(problem, prob, (csv, plot),
                                                              export, force)
    from ..solve import solve  # looked up when called: planner.solve.solve may be replaced
    result = solve(prob, progress=progress, simulate=simulate)
    _validate_writable(problem, prob, result, force)
    if on_solved is not None:
        on_solved(result)
    csv, plot = csv_target.path, plot_target.path if plot_target else None
    report, exported = _write_all(problem, prob, result, (None if to_stdout else csv, plot),
                                  (force, simulate), export and (export, export_target.path))
    return PlanFiles(result, report, csv, None if to_stdout else csv + ".json", plot, exported)


def _write_all(problem, prob, result, files, flags, export) -> tuple:
    """The picture, CSV and sidecar of ``files`` = (csv or None for stdout,
    plot) (:func:`_write`, ``flags`` = (force, simulate)) and the export
    ``export`` = (request, path) or None (:func:`_write_export`), renamed
    together at the end or none of them: (the exporter's report, the
    export's summary or None)."""
    (csv, plot), (force, simulate) = files, flags
    with Outputs() as outputs:
        report = _write(problem, prob, result, csv, plot, force, simulate, outputs)
        exported = None if export is None else _write_export(prob.robot, result, csv, export,
                                                              outputs)
    return report, exported


def _checked_targets(problem, prob, files, export, force) -> tuple:
    """The targets of the CSV, the picture and the export (None when
    absent) of ``files`` = (csv, plot) and ``export``, checked before any
    planning (:func:`_validate_before_planning`)."""
    to_stdout = files[0] == "-"
    csv_target, plot_target = _targets(problem, prob, *files)
    export_target = _export_target(export, csv_target, to_stdout, force)
    _validate_before_planning(problem, prob, [csv_target, plot_target, export_target],
                              to_stdout, export)
    return csv_target, plot_target, export_target


def _export_target(export, csv_target, to_stdout, force):
    """The export's :class:`~planner.files.targets.Target` (None without
    one): as given (``--export-output``), else beside the CSV; InputError
    for an export with ``force`` or with the CSV on stdout."""
    if export is None:
        return None
    name = export.exporter.name
    if to_stdout:
        raise InputError(("--output",), f"the CSV goes to stdout, but --format {name} "
                         "exports the CSV file it writes: give -o FILE", "-")
    if force:
        raise InputError(("--force",), f"cannot be combined with --format {name}: --force "
                         "writes a plan that must never be played, an export is for playing "
                         "it (planner export refuses an infeasible CSV)")
    if export.output is not None:
        return Target(export.output, ("--export-output",), explicit=True)
    return Target(export.path_for(csv_target.path), ("--export-output",),
                  note=f"the default of --format {name}, beside the CSV")


def _validate_before_planning(problem, prob, targets, to_stdout, export=None) -> None:
    """InputError, before any planning, for a robot without a winch or an
    output that cannot be written (:func:`planner.files.targets.validate_outputs`):
    ``targets`` the CSV's, the picture's and the export's (None when absent),
    with the sidecars of the CSV and of the export, and the export's own
    rule (:meth:`~planner.export.formats.Exporter.check_target`)."""
    if prob.robot.winch is None:
        raise InputError(("robot", "winch"), "is required to export winch angles: give at "
                         "least drum_radius", file=problem)
    csv_target, plot_target, export_target = targets
    every = [plot_target] if to_stdout else [csv_target, csv_target.sidecar(), plot_target]
    if export_target is not None:
        every += [export_target, export_target.sidecar()]
    validate_outputs([t for t in every if t is not None], inputs={"the problem file": problem})
    if export_target is not None:
        export.exporter.check_target(export_target)


def _validate_writable(problem, prob, result, force) -> None:
    """InputError for a plan of more than :data:`MAX_ROWS` rows; InfeasibleError
    for a failed plan, unless ``force`` and it has a trajectory."""
    if result.success and result.trajectory.duration * prob.output.rate > MAX_ROWS:
        raise InputError(("output", "rate"), f"the motion lasts "
                         f"{result.trajectory.duration:.1f} s: "
                         f"at this rate the CSV would have more than {MAX_ROWS:.0e} rows",
                         prob.output.rate, file=problem)
    if not result.success and not (force and result.trajectory is not None):
        raise InfeasibleError(_infeasible_text(result), result=result)


def _targets(problem, prob, csv, plot) -> tuple:
    """The CSV's :class:`~planner.files.targets.Target` and the picture's (or None):
    as given, else from the problem file, else the default CSV path."""
    if csv is not None:
        csv_target = Target(csv, ("--output",), explicit=True)
    elif prob.output.csv is not None:
        csv_target = Target(prob.output.csv, ("output", "csv"), file=problem)
    else:
        csv_target = Target(os.path.join("out", Path(problem).stem + ".csv"), ("--output",),
                            note="the default")
    if plot is not None:
        plot_target = Target(plot, ("--plot",), explicit=True)
    elif prob.output.plot is not None:
        plot_target = Target(prob.output.plot, ("output", "plot"), file=problem)
    else:
        plot_target = None
    return csv_target, plot_target


def _write(problem, prob, result, csv, plot, force, simulate, outputs):
    """The picture (first: a failing one writes nothing), then the CSV and
    its sidecar (to stdout when ``csv`` is None), staged in ``outputs``
    (renamed together when its block ends); the exporter's report.  Its
    refusals are :class:`planner.InfeasibleError` with the planner's
    ``result``."""
    try:
        if plot:
            samples = result.trajectory.sample(prob.output.rate)
            outputs.folder(plot)
            write_figure(plot, lambda fh: plots.plot_plan(prob.robot, samples, fh,
                                                          title=Path(problem).name))
        if csv is not None:
            outputs.folder(csv)
        return export_csv(prob.robot, result.trajectory,
                          sys.stdout if csv is None else csv, rate=prob.output.rate,
                          problem_hash=f"sha256:{prob.sha256}", force=force,
                          source=problem, simulate=simulate)
    except InfeasibleError as exc:
        if exc.report is not None:
            raise InfeasibleError(f"the exporter's check rejects the trajectory: "
                                  f"{exc.report.violations[0].describe()}",
                                  report=exc.report, result=result) from None
        raise InfeasibleError(str(exc), gate=exc.gate, result=result) from None
    except InputError:
        raise
    except ValueError as exc:            # not at rest at the ends, or outside the SEW
        raise InfeasibleError(f"the exporter refuses the trajectory: {exc}",
                              result=result) from None


def _write_export(robot, result, csv, export, outputs) -> dict:
    """The export ``export`` = (request, path) of the CSV ``csv`` staged in
    ``outputs`` (read from its temporary file, recorded under its name),
    staged there too: its summary.  A refusal (the PVT table's elastic
    gate) is an InfeasibleError whose ``payload["export"]`` is the export's
    summary; the block then writes nothing."""
    request, path = export
    staged = outputs.pending(csv)
    outputs.folder(path)
    try:
        return request.write(robot, read_csv(staged), path, csv=csv, csv_file=staged)
    except InfeasibleError as exc:
        raise InfeasibleError(f"--format {request.exporter.name}: {exc}; so nothing is "
                              "written, not the CSV either", result=result,
                              payload={"export": exc.payload}) from None


def _infeasible_text(result) -> str:
    """The message for an infeasible plan: the reason and the first violation."""
    text = result.message
    if result.report is not None and not result.report.feasible:
        first = result.report.violations[0].describe()
        if first not in text:
            text += "\n  " + first
    return text
