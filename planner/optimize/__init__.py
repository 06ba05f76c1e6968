"""The optimisation machinery: transcriptions, solvers and smoothing.

Exact stage-wise derivatives (:mod:`.stagewise`), CasADi functions compiled
to C for long studies (:mod:`.compiled`), the C2 jerk transcription solved
by IPOPT with its warm starts and refinement (:mod:`.transcription`), and
the smoothing that makes a plan playable on elastic cables
(:mod:`.smoothing`).  It may import files, robot, feasibility and problem;
it knows no motion type.
"""
