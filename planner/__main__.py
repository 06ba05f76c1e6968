"""``python -m planner``: the ``planner`` command (:func:`planner.cli.main`).

SIGINT and SIGTERM are handled from the first moment, before the command's
imports (a second or more): exit 130 with one line, nothing written
(:class:`planner.cli.Interrupts` takes over once the command runs).  A
signal that was ignored when the process started stays ignored.
"""

import os
import signal
import sys


def _interrupted(signum, frame):
    sys.stderr.write(f"planner: interrupted ({signal.Signals(signum).name}): nothing written\n")
    sys.stderr.flush()
    os._exit(130)


#: Marks the handler as this one: once the command is over, signals are ignored
#: (:class:`planner.cli.Interrupts`).
_interrupted.planner_startup = True  # type: ignore[attr-defined]  # a marker

for _sig in (signal.SIGINT, signal.SIGTERM):
    if signal.getsignal(_sig) is not signal.SIG_IGN:
        signal.signal(_sig, _interrupted)

from .cli import main  # noqa: E402  (after the handlers, on purpose)

main(prog_name="planner")
