"""Studies: many plans at once, on Dask, resumable.

Parameter sweeps (:mod:`.sweep`, their varied keys checked in
:mod:`.varied`, their tables on disk in :mod:`.tablefile`) and reach maps
(:mod:`.reach`), the per-case cache that makes them resumable
(:mod:`.casecache`) and their figures (:mod:`.studyplots`); they run on
the Dask cluster of :mod:`planner.cluster`.  It may import every layer
below the command line.
"""
