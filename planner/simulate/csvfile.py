"""A CSV file played on the robot of a problem file (:func:`simulate_csv`),
and the refusal of one too long to simulate (:func:`refuse_long_csv`)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable, Optional

import numpy as np
from numpy.typing import ArrayLike

from ..files import bounds
from ..robot.elastic import winch_lead
from ..errors import InputError
from ..problem.problem import highest_mode_bound, load_problem
from ..files.userfile import open_regular, read_line
from .outcome import SimResult
from .rows import csv_source
from .inmemory import simulate
from .stream import DEFAULT_TOLERANCE, too_long
import os

if TYPE_CHECKING:
    from ..robot.robot import Robot


def simulate_csv(problem_path: str | os.PathLike, csv_path: str | os.PathLike,
                 com_offset: Optional[ArrayLike] = None, stiffness: Optional[ArrayLike] = None,
                 length_error: Optional[ArrayLike] = None, damping: Optional[float] = None,
                 lag: Optional[float] = None, tolerance: float = DEFAULT_TOLERANCE,
                 engine: str = "builtin", **options) -> SimResult:
    """Simulate a controller CSV on the robot of a problem file.

    The file is read twice, in chunks (:func:`csv_source`), and simulated
    window by window (:func:`simulate_stream`): the memory stays flat in its
    rows (docs/csv-format.md, "Large files"); its work is bounded
    by :data:`~planner.files.bounds.MAX_SIMULATION_STEPS`
    (:func:`refuse_long_csv`).

    Parameters
    ----------
    problem_path : str or os.PathLike
        The problem file (its ``robot:`` is used).
    csv_path : str or os.PathLike
        A CSV written by ``planner plan`` / :func:`planner.export_csv`.
    com_offset, stiffness, length_error, damping, lag, tolerance
        As in :func:`simulate`; for a problem whose ``uncertainty`` has a
        winch lag, ``lag`` defaults to half of it (the lag its CSVs are
        commanded for, :func:`planner.robot.elastic.winch_lead`; 0 for none).
    engine : str
        ``builtin``, or ``mujoco`` (the second judge, :mod:`.mujoco_engine`).
    **options
        Of :func:`simulate` (``inertia``, ``dt``, ``slack_tension``...).

    Returns
    -------
    SimResult
        ``.ok``: every cable stayed taut and the platform stayed within
        ``tolerance`` of the plan; ``.message`` says when and which cable
        went slack, or when the platform left the plan.

    Raises
    ------
    planner.InputError
        For a bad problem file.
    ValueError
        For an unreadable CSV, one planned for another robot, or one that
        does not start at rest; a bad parameter; a run that diverged.
    """
    robot = load_problem(problem_path).robot
    if lag is None and winch_lead(robot):
        lag = winch_lead(robot)           # the lag the command was fed forward for
    refuse_long_csv(robot, csv_path)
    run = _engine(engine)
    try:
        with np.errstate(all="ignore"):     # values far off are judged, not warned about
            return run(robot, csv_source(csv_path), com_offset=com_offset,
                       stiffness=stiffness, length_error=length_error, damping=damping,
                       lag=lag, tolerance=tolerance, **options)
    except ValueError as exc:
        if isinstance(exc, InputError) or str(exc).startswith(f"{csv_path}:"):
            raise
        raise ValueError(f"{csv_path}: {exc}") from None
    except FloatingPointError as exc:    # a step given by hand, too long for the damping
        raise ValueError(f"{csv_path}: {exc}: the step dt is too long for this robot's "
                         "modes and damping; leave dt to the simulator") from None


def _engine(name: str) -> Callable[..., SimResult]:
    """The simulation function of an engine: ``builtin`` or ``mujoco``."""
    if name == "builtin":
        return simulate
    if name == "mujoco":
        from .mujoco_engine import simulate_mujoco
        return simulate_mujoco
    raise ValueError(f"engine must be builtin or mujoco, got {name!r}")


def refuse_long_csv(robot: Robot, path: str | os.PathLike, max_rows: Optional[int] = None) -> None:
    """Refuse, before reading it, a CSV too long to simulate.

    The simulation streams (:func:`simulate_csv`), so only its work is
    bounded; ``max_rows`` bounds the rows too, for a caller that holds the
    CSV whole (``planner certify``: its runs share the columns in memory).

    The rows are the file's lines less the header; the steps per row those
    that keep :func:`planner.problem.problem.highest_mode_bound` x step <= 0.5 at the
    step between the first two rows.  A file whose first rows cannot be read
    is left to the reader, which says why.

    Raises
    ------
    ValueError
        ``path: ...`` when rows x steps per row exceeds
        :data:`~planner.files.bounds.MAX_SIMULATION_STEPS` (which also bounds the
        rows: at least one step a row), or the rows ``max_rows``.
    """
    try:
        with open_regular(path) as fh:
            head = [read_line(fh, path) for _ in range(3)]
            lines = sum(line.endswith(b"\n") for line in head)
            tail = head[-1]
            for block in iter(lambda: fh.read(1 << 20), b""):
                lines += block.count(b"\n")
                tail = block
        names = [n.strip() for n in head[0].decode("utf-8-sig").split(",")]
        k = names.index("t")
        step = float(head[2].split(b",")[k]) - float(head[1].split(b",")[k])
    except (OSError, UnicodeDecodeError, ValueError, IndexError):
        return
    rows = lines + (0 if tail.endswith(b"\n") else 1) - 1     # less the header
    if not (step > 0 and math.isfinite(step)) or rows < 2:
        return
    ratio = highest_mode_bound(robot) * step / bounds.SIMULATION_STEP_FACTOR
    substeps = max(1, math.ceil(ratio - 1e-9)) if math.isfinite(ratio) else math.inf
    if (rows - 1) * substeps > bounds.MAX_SIMULATION_STEPS:
        raise ValueError(f"{path}: {too_long(rows, substeps)}")
    if max_rows is not None and rows > max_rows:
        raise ValueError(f"{path}: {rows} rows, more than certify holds in memory for its "
                         f"runs ({max_rows} rows, planner.files.bounds.MAX_SIMULATION_ROWS); "
                         "planner simulate and planner check stream it")
