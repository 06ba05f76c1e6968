"""Parameter sweeps: one base problem, some of its keys varied over a grid.

A sweep file (``planner sweep SWEEP.yaml``)::

    base: ../problems/p2p_single_sec7.yaml     # relative to the sweep file
    vary:
      robot.layout.platform_radius: [0.85, 0.9, 1.0]
      robot.mass: {from: 1.0, to: 4.0, num: 4}
      motion.targets.0: [[0.6, 0, -1.2], [0.8, 0, -1.2]]

Each key of ``vary`` is a dotted path into the base problem's mapping
(integer parts index lists); its values are a list or an evenly spaced
range ``{from, to, num}`` (``num`` >= 1 values from ``from`` to ``to``, both
included).  The cases are the Cartesian product, the last key varying
fastest, at most :data:`MAX_CASES`.  Everything is checked before any case
runs (:func:`load_sweep`): an unknown path, a value of another kind than
the base's (a number for a number, a list of as many entries for a list,
true/false for a flag, text for text; a key the base leaves out is judged
by the schema), an empty list or range, a grid over the row limit -- each
is bad input naming its key.  A case whose values
have the right kinds but that the problem's own checks refuse (a platform
radius that makes cables cross, a target outside the frame) is a row with
status ``bad input`` and the message, and the sweep goes on.

The cases run on Dask (:func:`run_cases`), each ``solve(problem,
simulate=True)``: feasible means what ``planner plan`` means, verified at
2 kHz on the rigid model and gated on the elastic simulation.  Finished
cases are kept in a :class:`planner.studies.casecache.CaseCache`, so a killed sweep
resumes where it stopped.  The table (:func:`table`) has one row per case
in grid order.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import Optional, cast

import numpy as np

from .casecache import CaseCache, case_key
from ..optimize.compiled import compiling
from ..feasibility.constraints import CATALOGUE, CONSTRAINTS
from ..errors import InputError
from ..motions.warmstart import WarmStart
from ..problem.problem import problem_from_dict
from ..solve import solve
from ..files.yamlio import load_yaml
from .varied import validate_kind, is_number, key_parts, refuse_overlaps, refuse_repeats
from .tablefile import read_table, table_format, write_table  # noqa: F401 (imported from here)

#: Largest number of cases (rows) of a sweep or a reach map.
MAX_CASES = 20_000
#: Largest number of values of one ``{from, to, num}`` range.
MAX_RANGE = MAX_CASES
#: Row statuses.
FEASIBLE, INFEASIBLE, BAD_INPUT, ERROR = "feasible", "infeasible", "bad input", "error"
#: Columns of the table besides the varied parameters and the margins.
HEAD, TAIL = ("case",), ("status", "reason", "duration", "binding", "blocking")
#: The margin columns, ``margin_<constraint>``, in the verifier's order.
MARGIN_COLUMNS = tuple(f"margin_{c.name}" for c in CATALOGUE)


@dataclass
class Case:
    """One resolved problem of a study.

    Attributes
    ----------
    key : str
        :func:`planner.studies.casecache.case_key` of ``data``.
    values : tuple
        The value of each varied parameter (the table's parameter columns).
    data : dict
        The resolved problem mapping (checked by the problem's own checks
        only where it runs: :func:`run_case`).
    parent : str or None
        In a warm-started study (a reach map): the key of the case whose plan
        starts this one's search (:func:`run_case`); None for a root.
    """

    key: str
    values: tuple
    data: dict
    parent: Optional[str] = None


@dataclass
class Sweep:
    """A parsed sweep file.

    Attributes
    ----------
    path : str
    base : str
        The base problem file, as resolved (relative to the sweep file).
    names : tuple of str
        The varied paths, in file order.
    cases : list of Case
        The grid, last parameter fastest.
    """

    path: str
    base: str
    names: tuple
    cases: list = field(default_factory=list)


# ------------------------------------------------------------------ parsing
def load_sweep(path) -> Sweep:
    """Read a sweep file and resolve and check every case (nothing runs).

    Raises
    ------
    InputError
        One line naming the sweep file, the key and the value.
    """
    doc = load_yaml(path)
    name = str(path)
    try:
        sweep = _sweep_from(doc.data, name)
    except InputError as err:
        raise doc.locate(err) from None
    return sweep


def _sweep_from(data, name: str) -> Sweep:
    if not isinstance(data, dict):
        raise InputError((), "a sweep file must be a mapping with keys base and vary", data)
    for key in data:
        if key not in ("base", "vary"):
            raise InputError((key,), f"unknown key `{key}`; expected base and vary")
    for key in ("base", "vary"):
        if key not in data:
            raise InputError((key,), "required key is missing")
    base = data["base"]
    if not isinstance(base, str) or not base:
        raise InputError(("base",), "must be the path of a problem file", base)
    base_path = os.path.join(os.path.dirname(name), base)
    try:
        problem = cast(dict, load_yaml(base_path).data)    # problem_from_dict checks it
        problem_from_dict(problem, base_path)
    except InputError as err:
        raise InputError(("base",), f"the base problem is not valid: {err}", base) from None
    vary = data["vary"]
    if not isinstance(vary, dict) or not vary:
        raise InputError(("vary",), "must be a mapping of dotted key paths to lists of "
                         "values or {from, to, num}", vary)
    names = tuple(str(k) for k in vary)
    grids = [_values(("vary", k), vary[k]) for k in vary]
    count = math.prod(len(g) for g in grids)
    if count > MAX_CASES:
        raise InputError(("vary",), f"the grid has {count} cases, over the limit of "
                         f"{MAX_CASES}", " x ".join(str(len(g)) for g in grids))
    refuse_overlaps(names)
    for k, grid in zip(names, grids):
        refuse_repeats(("vary", k), grid)
    for k, grid in zip(names, grids):
        for value in grid:
            if not validate_kind(problem, k, value):
                _validate_new_key(problem, k, value)
    cases = [resolve_case(problem, dict(zip(names, values)))
             for values in itertools.product(*grids)]
    return Sweep(name, base_path, names, cases)


def _validate_new_key(problem: dict, path: str, value) -> None:
    """A key the base leaves out: the schema judges its name and its value
    (an error elsewhere is the case's own, a row ``bad input``)."""
    parts = tuple(key_parts(path))
    try:
        problem_from_dict(resolve_case(problem, {path: value}).data, "<case>")
    except InputError as err:
        if err.key[:len(parts)] == parts:
            raise InputError(("vary", path), ("unknown path: " if "unknown key" in err.message
                                              else "") + err.message, value) from None


def _values(key, spec) -> list:
    """The values of one varied key: a list, or ``{from, to, num}``."""
    if isinstance(spec, list):
        if not spec:
            raise InputError(key, "is an empty list: give at least one value", spec)
        return spec
    if isinstance(spec, dict):
        if set(spec) != {"from", "to", "num"}:
            raise InputError(key, "a range is {from, to, num}", spec)
        lo, hi, num = spec["from"], spec["to"], spec["num"]
        for part, value in (("from", lo), ("to", hi)):
            if not is_number(value) or not math.isfinite(value):
                raise InputError(key + (part,), "must be a finite number", value)
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise InputError(key + ("num",), "is an empty range: num must be an integer >= 1",
                             num)
        if num > MAX_RANGE:
            raise InputError(key + ("num",), f"over the limit of {MAX_RANGE} values", num)
        return np.linspace(float(lo), float(hi), num).tolist()
    raise InputError(key, "must be a list of values or {from, to, num}", spec)


def resolve_case(problem: dict, values: dict) -> Case:
    """The case of ``problem`` with ``values`` (dotted path -> value) set."""
    data = json.loads(json.dumps(problem))                  # a deep copy, plain data
    for path, value in values.items():
        parts = key_parts(path)
        node = data
        for part in parts[:-1]:
            node = node[part]
        node[parts[-1]] = json.loads(json.dumps(value))
    return Case(case_key(data), tuple(values.values()), data)


# ------------------------------------------------------------------ running
def run_case(data: dict, parent: Optional[dict] = None, warm_started: bool = False) -> dict:
    """Plan one case (a Dask task): its row, without the parameter values.

    Parameters
    ----------
    data : dict
        The resolved problem mapping.
    parent : dict, optional
        The row of the case that warm-starts this one (its ``warm_start``, if any,
        starts the search: :class:`planner.motions.warmstart.WarmStart`).
    warm_started : bool
        Give the row a ``warm_start`` for the cases this one warm-starts: the plan's own
        min-time motion when feasible, else the warm start it was given (or None).

    Returns
    -------
    dict
        ``case``, ``status``, ``reason``, ``duration`` (s, NaN unless
        feasible), ``binding`` (the constraint with the smallest margin
        relative to its scale, :attr:`planner.feasibility.constraints.Constraint.scale`),
        ``blocking`` (for an infeasible case: the violated constraint, or
        ``elastic gate``), ``margins`` (constraint -> worst margin, in its
        unit) and ``solve_time`` (s, wall time of this case).
    """
    start = time.perf_counter()
    given = None if parent is None else parent.get("warm_start")
    row = {"case": case_key(data), "status": BAD_INPUT, "reason": "", "duration": math.nan,
           "binding": "", "blocking": "", "margins": {}}
    if warm_started:
        row["warm_start"] = given
    try:
        problem = problem_from_dict(data, "<case>")
        with compiling():                # a worker solves its programs many times
            result = solve(problem, progress=False, simulate=True,
                           warm_start=None if given is None else WarmStart.from_dict(given))
    except InputError as err:
        row.update(reason=str(err), solve_time=time.perf_counter() - start)
        return row
    if warm_started and result.success and result.warm_start is not None:
        row["warm_start"] = result.warm_start.to_dict()
    report = result.report
    if report is not None:
        margins = {n: float(c.margin) for n, c in report.constraints.items()}
        row["margins"] = margins
        if margins:
            row["binding"] = min(margins, key=lambda n: margins[n]
                                 / CONSTRAINTS[n].scale(problem.robot))
    if result.success:
        assert result.trajectory is not None            # a success has its motion
        row.update(status=FEASIBLE, duration=float(result.trajectory.duration))
    else:
        row.update(status=INFEASIBLE, reason=" ".join(result.message.split()),
                   blocking=blocking(result))
    row["solve_time"] = time.perf_counter() - start
    return row


def blocking(result) -> str:
    """The constraint that blocks an infeasible :class:`planner.feasibility.result.Result`:
    the verifier's first violation, else the first constraint its message
    names (a target refused before any solve), else ``elastic gate`` when
    the elastic simulation failed it."""
    if result.report is not None and result.report.violations:
        return result.report.violations[0].name
    text = result.message
    found = [(text.find(c.name), c.name) for c in CATALOGUE if c.name in text]
    if found:
        return min(found)[1]
    return "elastic gate" if "simulation" in text else "unknown"


def run_cases(cases, cache: CaseCache, client, progress: bool = False,
              desc: str = "cases", warm_started: bool = False) -> dict:
    """Run the cases that ``cache`` does not hold yet on a Dask client.

    Each distinct case runs once (in the order given, so a caller can put
    the first wanted first); each finished row is stored in ``cache`` as
    it arrives.  Rows of status ``error`` (an exception of the planner) are
    not stored, so that a rerun tries them again.  A case with a
    ``parent`` runs after it, on its row (a Dask dependency, or the stored
    row of a finished parent), so a resumed study warm-starts every case as an
    uninterrupted one does.

    Parameters
    ----------
    cases : list of Case
        Every parent before its children.
    cache : CaseCache
        Open (inside its ``with`` block).
    client : dask.distributed.Client
    progress : bool
        A tqdm bar over the cases to run.
    warm_started : bool
        Rows carry a ``warm_start`` for their children (:func:`run_case`).

    Returns
    -------
    dict
        key -> row, for every case.
    """
    from dask.distributed import as_completed
    rows, todo = _cached(cases, cache)
    bar = None
    if progress and todo:
        from tqdm import tqdm
        bar = tqdm(total=len(todo), desc=desc, unit="case", leave=False)
    submitted = _submit(client, todo, rows, warm_started)
    futures = {future: k for k, future in submitted.items()}
    for future in as_completed(futures):
        key = futures[future]
        if future.status == "error":
            rows[key] = _error_row(key, future.exception())
        else:
            rows[key] = dict(future.result(), case=key)
            cache.put(rows[key])
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return rows


def _cached(cases, cache: CaseCache) -> tuple:
    """(key -> row of the distinct cases ``cache`` holds, key -> Case of the
    others, in the order given)."""
    rows, todo = {}, {}
    for case in cases:
        if case.key in rows or case.key in todo:
            continue
        row = cache.get(case.key)
        if row is None:
            todo[case.key] = case
        else:
            rows[case.key] = row
    return rows, todo


def _submit(client, todo: dict, rows: dict, warm_started: bool) -> dict:
    """Key -> the future of :func:`run_case` of each case of ``todo``, on its
    parent's future or stored row; ValueError for a case before its parent."""
    submitted: dict = {}
    for k, c in todo.items():
        if c.parent is not None and c.parent not in submitted and c.parent not in rows:
            raise ValueError(f"case {k} comes before its parent {c.parent}")
        parent = None if c.parent is None else submitted.get(c.parent, rows.get(c.parent))
        submitted[k] = client.submit(run_case, c.data, parent, warm_started, key=f"case-{k}",
                                     pure=False)
    return submitted


def _error_row(key, exc) -> dict:
    """The row of a case whose run raised ``exc`` (status ``error``)."""
    return {"case": key, "status": ERROR, "duration": math.nan, "binding": "",
            "blocking": "", "margins": {}, "solve_time": math.nan,
            "reason": " ".join(f"{type(exc).__name__}: {exc}".split())}


# ------------------------------------------------------------------ the table
def table(sweep: Sweep, rows: dict) -> dict:
    """The sweep's table: column name -> list, one entry per case in grid
    order: ``case``, each varied path, ``status``, ``reason``,
    ``duration``, ``binding``, ``blocking``, ``margin_<constraint>`` for
    each constraint checked in any row, ``solve_time``.  A parameter whose
    values are all numbers is a float column, else its values' JSON text.
    """
    out = {"case": [c.key for c in sweep.cases]}
    for k, name in enumerate(sweep.names):
        values = [c.values[k] for c in sweep.cases]
        out[name] = [float(v) for v in values] if all(map(is_number, values)) \
            else [json.dumps(v) for v in values]
    out.update(row_columns([rows[c.key] for c in sweep.cases]))
    return out


def row_columns(rows) -> dict:
    """The columns from ``status`` to ``solve_time`` of a list of rows."""
    out = {name: [r[name] for r in rows] for name in TAIL}
    present = {n for r in rows for n in r["margins"]}
    for c in CATALOGUE:
        if c.name in present:
            out[f"margin_{c.name}"] = [r["margins"].get(c.name, math.nan) for r in rows]
    out["solve_time"] = [r["solve_time"] for r in rows]
    return out
