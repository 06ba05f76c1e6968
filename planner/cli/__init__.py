"""The ``planner`` command, thin over the library.

Exit codes: 0 done and feasible; 1 the motion (or CSV) is infeasible, with
the constraint, cable and time; 2 bad input, one line naming the file, key
and value; 130 interrupted (SIGINT or SIGTERM: one line, no temporary file
left, nothing half-written).  Output paths are checked before any work
(:func:`planner.files.targets.validate_outputs`), and a run's files are put in place
together (:class:`planner.files.atomic.Outputs`).  Built with click (maintained,
composable commands, ``--help`` for free, the same exit code 2 for usage
errors).

The group and what every command shares are in :mod:`planner.cli.group`;
the commands in :mod:`planner.cli.planning` (validate, init, workspace,
plan, check), :mod:`planner.cli.playback` (simulate, certify, animate),
:mod:`planner.cli.studies` (sweep, reach), :mod:`planner.cli.exporting`
(export), :mod:`planner.cli.modelling` (model) and
:mod:`planner.cli.streaming` (stream: the online planner on JSON lines),
which register
themselves on :func:`main` when imported here.
The commands import the library inside their bodies: the command starts at
once and handles signals from its first moment (:mod:`planner.__main__`).
"""

from . import (exporting, modelling, planning, playback,  # they add their commands to main
               streaming, studies)
from .group import (EXIT_BAD_INPUT, EXIT_INFEASIBLE, EXIT_INTERRUPTED, JSON_SCHEMA,
                    Interrupts, Output, main)

__all__ = ["EXIT_BAD_INPUT", "EXIT_INFEASIBLE", "EXIT_INTERRUPTED", "JSON_SCHEMA",
           "Interrupts", "Output", "exporting", "main", "modelling", "planning", "playback",
           "streaming", "studies"]
