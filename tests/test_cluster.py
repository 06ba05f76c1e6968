"""The local Dask cluster of the parallel commands: its workers and their
environment."""

import os

from planner.cluster import dask_client


def _environ():
    return {k: os.environ.get(k) for k in ("MALLOC_TRIM_THRESHOLD_", "OMP_NUM_THREADS")}


def test_a_local_cluster_has_its_workers_without_dasks_malloc_trim_threshold():
    with dask_client(workers=1) as client:
        seen = client.run(_environ)
        threads = {w["nthreads"] for w in client.scheduler_info()["workers"].values()}
    assert len(seen) == 1 and threads == {1}
    (env,) = seen.values()
    # Unset (glibc's dynamic mmap threshold), unless this process has it set.
    assert env["MALLOC_TRIM_THRESHOLD_"] == os.environ.get("MALLOC_TRIM_THRESHOLD_")
    assert env["OMP_NUM_THREADS"] == os.environ.get("OMP_NUM_THREADS", "1")   # Dask's kept
