"""Files: what the planner reads and how it writes (the foundation).

The schema of a problem file and its bounds on the work a file may ask for
(:mod:`.schema`), YAML read with the line of every key (:mod:`.yamlio`), the
one way to open a file a user names (:mod:`.userfile`), controller CSVs read
in flat memory (:mod:`.csvread`), files written whole or not at all
(:mod:`.atomic`) and output paths checked before any work (:mod:`.targets`).
It imports :mod:`planner.errors`, :mod:`planner.version` and its own modules
only: no physics.
"""
