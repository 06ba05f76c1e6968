"""The robot and its physics: geometry, kinetostatics, hardware, elasticity.

The robot of the paper's Sec. 2 (:mod:`.robot`) and its Sec. 7 layout
(:mod:`.layouts`); the tensions of a motion, Secs. 3-4, one definition run
by numpy and CasADi (:mod:`.kinetostatics`); the workspaces and singularity
loci (:mod:`.workspace`, the static workspace's prism in :mod:`.prism`) and
the cable interference planes of Sec. 6 (:mod:`.interference`); the limits,
winches, cable elasticity and inertia (:mod:`.hardware`), cable-length rates
and winch angles (:mod:`.winch`), the elastic stretch and its compensation
(:mod:`.elastic`), the CSV's columns (:mod:`.columns`), 3-vectors shared by
numpy and CasADi (:mod:`.vec3`), the planes of mirror symmetry
(:mod:`.symmetry`) and the uncertainty set, the robot you may have
(:mod:`.uncertainty`).  It may import :mod:`planner.files`; nothing that
checks or plans.
"""
