"""``python -m planner``: the ``planner`` command (:func:`planner.cli.main`)."""

from .cli import main

main(prog_name="planner")
