"""The Dask cluster a parallel command runs on.

:func:`dask_client` gives a client of an existing cluster, by the address
of its scheduler (``tcp://host:8786``), or of a local cluster of this
machine's cores: one process per worker, one thread each (the solvers and
the simulator are single-threaded numpy and CasADi code, and a process per
worker keeps each one's compiled programs to itself).  The local cluster is
closed when the block ends; an existing one is left running.

The local workers run without the ``MALLOC_TRIM_THRESHOLD_`` that Dask's
nannies set by default (:data:`WORKER_ENVIRON`): with any fixed trim
threshold glibc also stops raising its mmap threshold, so every array over
128 kB (a verification's samples, a smoothing's lags) is mapped, faulted in
and unmapped anew.  Without it a reach map's point takes 26 % less CPU time
(2-core Xeon, 45 seeded points planned one after another on one worker:
36.3-37.8 s of CPU time with it, 27.3-27.4 s without, twice each).
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from typing import Optional

from .errors import InputError

#: Seconds to wait for an existing scheduler before giving up.
CONNECT_TIMEOUT = 10.0

#: Dask configuration of the local cluster's nannies: None unsets a variable
#: of Dask's default worker environment.
WORKER_ENVIRON = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


@contextmanager
def dask_client(scheduler: Optional[str] = None, workers: Optional[int] = None):
    """A :class:`dask.distributed.Client` for the duration of a ``with`` block.

    Parameters
    ----------
    scheduler : str, optional
        Address of an existing Dask scheduler; default a local cluster.
    workers : int, optional
        Workers of the local cluster (default: the machine's cores).

    Yields
    ------
    dask.distributed.Client

    Raises
    ------
    InputError
        Key ``--scheduler``, when no scheduler answers at that address within
        :data:`CONNECT_TIMEOUT` or the address is not one.
    """
    import dask
    from dask.distributed import Client, LocalCluster
    if scheduler:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise InputError(("--scheduler",), f"cannot reach the Dask scheduler: {reason}",
                             scheduler) from None
        cluster = None
    else:
        with dask.config.set(WORKER_ENVIRON):
            cluster = LocalCluster(n_workers=int(workers or os.cpu_count() or 1),
                                   threads_per_worker=1, processes=True,
                                   # The scheduler serves HTTP whatever the dashboard: on
                                   # a free port, so two clusters at once print no warning.
                                   dashboard_address=":0",
                                   scheduler_kwargs={"dashboard": False})
        client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
