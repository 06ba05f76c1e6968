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
(the measurement: docs/design-studies.md, "On a cluster").

What can go wrong before the first task is bad input (:class:`InputError`,
one line, exit 2 in the CLI), not a traceback:

- A scheduler that accepts the TCP connection and never answers: Dask's
  connect timeout bounds the TCP connection only, not the handshake that
  follows (nor does ``distributed.comm.timeouts.tcp``, the kernel's
  keep-alive, which a silent but live peer answers).  The client is made
  asynchronously on an event loop of this module's own (:class:`_Session`)
  and awaited with one deadline for both (``connect_timeout``); the client
  is then used synchronously from the calling thread, as Dask allows for a
  client whose loop runs in another thread.
- A malformed Dask configuration (a YAML file of ``DASK_CONFIG``,
  ``~/.config/dask`` or ``/etc/dask`` that does not parse, which ``import
  dask`` already refuses; a value Dask cannot use, of a ``DASK_...``
  variable or of such a file): the file and line, or the variable or file
  that sets the value, are named.
- No usable temporary folder (``TMPDIR`` unwritable and no fallback, or
  ``ulimit -f 0``): the local cluster keeps its scratch space in a folder
  of its own, made first (and removed when the cluster closes, so that no
  ``dask-scratch-space`` stays behind).

SIGINT and SIGTERM while the block runs close the local cluster first (its
worker processes, their semaphores and the scratch folder), within
:data:`SIGNAL_CLOSE_TIMEOUT`, then go to the handler that was there before
(the CLI's, which exits 130 at once with :func:`os._exit`: without this,
the workers would outlive the command and the resource tracker of
:mod:`multiprocessing` would later print a warning about leaked semaphores).
The workers themselves ignore SIGINT (:func:`dask_setup`), which a Ctrl-C
sends them too.
"""

from __future__ import annotations

import ast
import asyncio
import logging
import os
import re
import shutil
import signal
import sys
import tempfile
import threading
from contextlib import contextmanager
from typing import Any, Iterator, Optional

from .errors import InputError

#: Seconds to wait for an existing scheduler (the connection and Dask's
#: handshake together) before giving up.
CONNECT_TIMEOUT = 10.0

#: Smallest and largest ``--connect-timeout``, s.
CONNECT_TIMEOUT_RANGE = (0.1, 3600.0)

#: Seconds a local cluster (its workers and scheduler) may take to close at
#: the end of the block.
CLOSE_TIMEOUT = 30.0

#: Seconds it may take on SIGINT or SIGTERM, before the previous handler runs.
SIGNAL_CLOSE_TIMEOUT = 10.0

#: Dask configuration of the local cluster's nannies: None unsets a variable
#: of Dask's default worker environment.
WORKER_ENVIRON = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}

#: Environment variables of Dask's that are not configuration values.
_NOT_CONFIG = ("DASK_CONFIG", "DASK_ROOT_CONFIG", "DASK_INTERNAL_INHERIT_CONFIG")

#: Longest reason quoted from an exception, characters.
_MAX_REASON = 160


@contextmanager
def dask_client(scheduler: Optional[str] = None, workers: Optional[int] = None,
                connect_timeout: Optional[float] = None) -> Iterator[Any]:
    """A :class:`dask.distributed.Client` for the duration of a ``with`` block.

    Parameters
    ----------
    scheduler : str, optional
        Address of an existing Dask scheduler; default a local cluster.
    workers : int, optional
        Workers of the local cluster (default: the machine's cores).
    connect_timeout : float, optional
        Seconds to wait for the scheduler at ``scheduler``, the connection
        and Dask's handshake together (default :data:`CONNECT_TIMEOUT`).

    Yields
    ------
    dask.distributed.Client

    Raises
    ------
    InputError
        Key ``--scheduler``, when no scheduler answers at that address within
        ``connect_timeout`` or the address is not one; with the file and line,
        when a Dask configuration file is malformed; without a key, when the
        Dask configuration of the environment is unusable or the local
        cluster cannot start (no usable temporary folder, say).
    """
    Client, LocalCluster = _load_dask()
    timeout = CONNECT_TIMEOUT if connect_timeout is None else float(connect_timeout)
    session = _Session()
    with session.closed_on_signal():
        try:
            if scheduler:
                client = session.connect(Client, scheduler, timeout)
            else:
                client = session.start_local(Client, LocalCluster, workers)
            yield client
        finally:
            session.close(CLOSE_TIMEOUT)


def dask_setup(worker: Any) -> None:
    """Dask's preload hook, run in each worker of a local cluster as it starts.

    The worker ignores SIGINT.  A Ctrl-C goes to the whole process group;
    the command's handler closes the cluster, workers and all, where each
    worker would otherwise stop on its own with a traceback.  (A Ctrl-C in
    the second or so a worker process takes to start still reaches it.)

    Parameters
    ----------
    worker : dask.distributed.Worker
    """
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _load_dask():
    """``Client`` and ``LocalCluster`` of :mod:`dask.distributed`, imported.

    Raises
    ------
    InputError
        When the import fails on Dask's configuration: a malformed file
        (its name and line) or a value of the environment Dask refuses.
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:                  # Dask not installed: said as Python says it
        raise
    except Exception as exc:             # noqa: BLE001 -- Dask reading its configuration
        raise _config_error(exc) from None
    return Client, LocalCluster


def _config_error(exc: Exception) -> InputError:
    """The one line of a failure of ``import dask``: the malformed
    configuration file (Dask names it in ``exc``), else the reason and the
    configuration the environment sets."""
    found = re.match(r"A dask config file at ('(?:[^'\\]|\\.)*'|\"(?:[^\"\\]|\\.)*\") is "
                     r"malformed(?: - (.*))?", str(exc), flags=re.S)
    if not found:
        return InputError((), f"cannot load Dask: {_reason(exc)}{_config_hint(exc)}")
    path = ast.literal_eval(found.group(1))
    problem, line = found.group(2), None
    if problem is None:                  # a YAML error: read again for its words and line
        import yaml
        try:
            with open(path, encoding="utf-8") as fh:
                yaml.safe_load(fh)
            problem = _reason(exc)
        except yaml.MarkedYAMLError as err:
            problem = err.problem or err.context or type(err).__name__
            line = err.problem_mark.line + 1 if err.problem_mark is not None else None
        except (OSError, ValueError, yaml.YAMLError) as err:
            problem = _reason(err)
    return InputError((), f"malformed Dask configuration file: {problem.strip()}; fix it or "
                          "remove it (Dask reads every .yaml, .yml and .json file of "
                          "$DASK_CONFIG, ~/.config/dask and /etc/dask)", file=path, line=line)


def _scratch_folder(parent: Optional[str]) -> str:
    """A new folder for a local cluster's scratch space, in ``parent`` (Dask's
    ``temporary-directory``, made if need be) or the system's temporary folder.

    Raises
    ------
    InputError
        When there is no folder to make it in, or it cannot be made.
    """
    try:
        if parent:
            os.makedirs(parent, exist_ok=True)
        return tempfile.mkdtemp(prefix="planner-dask-", dir=parent or None)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        fix = ("set Dask's temporary-directory to a writable folder" if parent else
               "set TMPDIR to a writable folder (and check ulimit -f)")
        raise InputError((), "the local Dask cluster could not start: no usable temporary "
                         f"folder ({where}{exc.strerror or exc}); {fix}{_config_hint(exc)}"
                         ) from None


def _causes(exc: BaseException) -> list:
    """``exc`` and the exceptions it was raised from, outermost first."""
    chain = [exc]
    while True:
        inner = exc.__cause__ or (None if exc.__suppress_context__ else exc.__context__)
        if inner is None or any(inner is seen for seen in chain):
            return chain
        chain.append(inner)
        exc = inner


def _reason(exc: BaseException) -> str:
    """The first line of the innermost cause of ``exc`` (Dask wraps the
    reason a cluster failed to start in one or two RuntimeErrors), or its
    type's name when it says nothing."""
    exc = _causes(exc)[-1]
    text = str(exc.args[0] if isinstance(exc, KeyError) and exc.args else exc).strip()
    text = text.splitlines()[0] if text else type(exc).__name__
    if len(text) > _MAX_REASON:          # its first sentence, or its start
        end = text.find(". ", 0, _MAX_REASON)
        text = text[:end] if end > 0 else text[:_MAX_REASON - 3] + "..."
    return text


def _config_hint(exc: BaseException, fallback: bool = True) -> str:
    """`` (check the Dask configuration of DASK_..., FILE)``: where the value
    that ``exc`` quotes was set, a variable of the environment or a Dask
    configuration file; else (``fallback``) every configuration variable of
    the environment; empty when there is none."""
    text = "\n".join(map(str, _causes(exc)))
    names = sorted(k for k in os.environ if k.startswith("DASK_") and k not in _NOT_CONFIG)
    quoted = [k for k in names if os.environ[k].strip() and os.environ[k].strip() in text]
    quoted += [str(path) for path, values in _config_files()
               if any(v.strip() and v.strip() in text for v in values)]
    where = quoted or (names if fallback else [])
    return f" (check the Dask configuration of {', '.join(where)})" if where else ""


def _config_files():
    """The Dask configuration files that ``import dask`` read, each with the
    text values it sets: ``(path, [str, ...])``; none before it is imported."""
    config = sys.modules.get("dask.config")
    if config is None:
        return []
    found = []
    for path, data in config.collect_yaml(config.paths, return_paths=True):
        values, todo = [], [data]
        while todo:
            item = todo.pop()
            if isinstance(item, dict):
                todo.extend(item.values())
            elif isinstance(item, list):
                todo.extend(item)
            elif isinstance(item, str):
                values.append(item)
        found.append((path, values))
    return found


class _Session:
    """The event loop, the cluster and the client of one :func:`dask_client`.

    The loop runs in a daemon thread of its own (``asyncio.run``, which
    cancels what Dask leaves pending when it stops); the client and the
    local cluster are made on it asynchronously, so that one deadline
    bounds their start, and a signal handler can close them even while
    they start.
    """

    def __init__(self):
        self.client = self.cluster = self.folder = None
        self.task = self.closed = None
        self.saved = {}
        ready = threading.Event()
        self.thread = threading.Thread(target=lambda: asyncio.run(self._serve(ready)),
                                       name="planner-dask", daemon=True)
        self.thread.start()
        ready.wait()

    async def _serve(self, ready: threading.Event) -> None:
        self.loop, self.stopped = asyncio.get_running_loop(), asyncio.Event()
        ready.set()
        await self.stopped.wait()

    def call(self, coro, timeout: Optional[float] = None):
        """Run ``coro`` on the loop and wait for its result (at most
        ``timeout`` s; the coroutine is cancelled on timeout)."""
        future = asyncio.run_coroutine_threadsafe(coro, self.loop)
        try:
            return future.result(timeout)
        except BaseException:
            future.cancel()
            raise

    async def _tracked(self, coro):
        """``coro``, known as the start under way (:meth:`_close`)."""
        self.task = asyncio.current_task()
        try:
            return await coro
        finally:
            self.task = None

    def connect(self, Client, address: str, timeout: float):
        """A client of the scheduler at ``address``, or an InputError (key
        ``--scheduler``) when it does not answer within ``timeout`` s."""
        async def start():
            client = Client(address, asynchronous=True, timeout=timeout)
            self.client = client
            return await client

        try:
            return self.call(self._tracked(asyncio.wait_for(start(), timeout)))
        except (asyncio.TimeoutError, TimeoutError):
            reason = f"no answer within {timeout:g} s (--connect-timeout)"
        except OSError as exc:
            reason = _reason(exc)
        except ValueError as exc:        # not an address, or a value Dask refuses
            reason = _reason(exc) + _config_hint(exc, fallback=False)
        except Exception as exc:         # noqa: BLE001 -- Dask refusing its configuration
            reason = _reason(exc) + _config_hint(exc)
        raise InputError(("--scheduler",), f"cannot reach the Dask scheduler: {reason}",
                         address)

    def start_local(self, Client, LocalCluster, workers: Optional[int]):
        """A client of a new local cluster of ``workers`` processes, its
        scratch space in a temporary folder of its own, or an InputError
        saying why it cannot start."""
        import dask
        self.folder = _scratch_folder(dask.config.get("temporary-directory", None))

        async def start():
            # Dask's log lines are quiet while it starts and closes (a failure
            # is the one line of the InputError), at Dask's usual WARNING
            # level in between: CRITICAL also keeps the workers' nanny loggers
            # from logging a failed start or the nanny's end.  The scheduler
            # serves HTTP whatever the dashboard: on a free port, so two
            # clusters at once print no warning.
            self.cluster = LocalCluster(n_workers=int(workers or os.cpu_count() or 1),
                                        threads_per_worker=1, processes=True,
                                        asynchronous=True, silence_logs=logging.CRITICAL,
                                        dashboard_address=":0",
                                        scheduler_kwargs={"dashboard": False})
            await self.cluster
            self.client = await Client(self.cluster, asynchronous=True)
            _dask_log_level(logging.WARNING)
            return self.client

        preload = dask.config.get("distributed.worker.preload", None) or []
        preload = [preload] if isinstance(preload, str) else list(preload)
        try:
            with dask.config.set({**WORKER_ENVIRON, "temporary-directory": self.folder,
                                  "distributed.worker.preload": preload + [__name__]}):
                return self.call(self._tracked(start()))
        except Exception as exc:         # noqa: BLE001 -- whatever stops the start
            raise InputError((), "the local Dask cluster could not start: "
                             f"{_reason(exc)}{_config_hint(exc)}") from None

    @contextmanager
    def closed_on_signal(self):
        """SIGINT and SIGTERM close this session, then go to the handler of
        before (main thread only; an ignored signal stays ignored)."""
        saved = {}
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                old = signal.getsignal(sig)
                if old not in (signal.SIG_IGN, None):
                    saved[sig] = old
                    signal.signal(sig, self._on_signal)
        self.saved = saved
        try:
            yield
        finally:
            for sig, old in saved.items():
                signal.signal(sig, old)

    def _on_signal(self, signum, frame):
        """Close, put the handlers of before back and hand them the signal."""
        self.close(SIGNAL_CLOSE_TIMEOUT)
        old = self.saved[signum]
        for sig, handler in self.saved.items():
            signal.signal(sig, handler)
        if callable(old):
            old(signum, frame)
        else:
            signal.raise_signal(signum)

    def close(self, timeout: float) -> None:
        """Close the client and the local cluster (at most ``timeout`` s),
        stop the loop and remove the scratch folder.  A call that
        interrupts another (a signal's) waits for the same close."""
        if self.closed is None and self.thread.is_alive():
            self.closed = asyncio.run_coroutine_threadsafe(self._close(), self.loop)
        try:
            if self.closed is not None:
                self.closed.result(timeout)
        except (Exception, asyncio.CancelledError):  # noqa: BLE001 -- closing whatever happens
            pass
        finally:
            if self.thread.is_alive():
                try:
                    self.loop.call_soon_threadsafe(self.stopped.set)
                except RuntimeError:     # the loop closed meanwhile
                    pass
                self.thread.join(timeout)
            if self.folder is not None:
                shutil.rmtree(self.folder, ignore_errors=True)

    async def _close(self) -> None:
        """Close the client, then the local cluster, quietly."""
        task = self.task
        if task is not None and not task.done():
            # A cluster's start runs to its end (a few seconds) so that all
            # it started is closed; a connection to a scheduler is dropped.
            if self.cluster is None:
                task.cancel()
            await asyncio.wait([task])
        if self.client is not None:
            await self.client.close()
        if self.cluster is not None:
            _dask_log_level(logging.CRITICAL)
            await self.cluster.close()


def _dask_log_level(level: int) -> None:
    """Set the level of the handlers on stderr of Dask's ``distributed``
    logger (what a :class:`~dask.distributed.LocalCluster`'s
    ``silence_logs`` sets, and sets back when the cluster closes)."""
    for handler in logging.getLogger("distributed").handlers:
        if isinstance(handler, logging.StreamHandler):
            handler.setLevel(level)
