"""Problems: a problem file turned into robot, motion and output.

:func:`~.problem.load_problem` and the :class:`~.problem.Problem` it gives
(:mod:`.problem`), and the example files shipped in the wheel
(:mod:`.shipped`).  It may import files, robot and feasibility.
"""
