"""``python -m planner.cli``: the ``planner`` command, as ``python -m planner``
(which installs the signal handlers before any import)."""

from .group import main

main()
