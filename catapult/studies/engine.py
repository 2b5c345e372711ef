"""The Dask engine of the studies: a local cluster started and stopped here, or an existing scheduler.

A local cluster has one single-threaded worker process per core, with BLAS limited to one thread
(:data:`WORKER_ENV`): the parallelism is the processes'. An existing cluster is named by its address
(``tcp://HOST:PORT``) or by ``$CATAPULT_DASK_SCHEDULER``; start its workers the same way
(``OMP_NUM_THREADS=1 dask worker tcp://HOST:PORT --nthreads 1``).

Ctrl-C: the launches of an in-process study run inside CasADi, whose integrators poll Python's signal
handlers from their right-hand sides; a :class:`KeyboardInterrupt` raised there becomes an integrator
failure (``rhs failed: KeyboardInterrupt``), which the study would record as a failed or differently
integrated sample and then carry on. :class:`DeferredInterrupt` keeps the exception out of CasADi: SIGINT only
sets a flag, and the study takes it between two samples (:meth:`DeferredInterrupt.check`), discarding the
chunk in progress. The workers of a local cluster ignore SIGINT (:func:`dask_setup`, run by each worker at
its start): Ctrl-C in a terminal reaches the whole process group, and the driving process alone stops the
study and closes the cluster. A Ctrl-C while the cluster starts is taken once it runs; a worker still
importing then (before :func:`dask_setup`) may print its own traceback, and the study still ends interrupted.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import socket
import threading
import urllib.parse
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

from catapult.studies.uncertainty import UncertaintyError

__all__ = ["SCHEDULER_ENV", "WORKERS_PER_CORE", "WORKER_ENV", "DeferredInterrupt", "EngineError", "check_scheduler",
           "check_workers", "dask_client", "dask_setup", "max_workers"]

#: Environment variable naming an existing Dask scheduler (``tcp://HOST:PORT``).
SCHEDULER_ENV = "CATAPULT_DASK_SCHEDULER"
#: Environment of local workers: single-threaded BLAS and OpenMP.
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class EngineError(UncertaintyError):
    """The engine cannot start: an unreachable scheduler (``field`` names the flag)."""


@contextlib.contextmanager
def dask_client(workers: int, scheduler: str | None = None) -> Iterator[tuple[Any, str]]:
    """A ``distributed.Client`` on a new local cluster or on ``scheduler``; both closed on exit.

    Parameters
    ----------
    workers : int
        Worker processes of a local cluster (ignored with ``scheduler``).
    scheduler : str, optional
        Address of an existing scheduler.

    Yields
    ------
    tuple
        The client and the engine's name (``local:K`` or the address).

    Raises
    ------
    EngineError
        When no scheduler answers at ``scheduler``.
    """
    from distributed import Client, LocalCluster

    cluster = None
    starting = DeferredInterrupt()  # a cluster half started cannot be closed: Ctrl-C is taken once it runs
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise EngineError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler there: {exc}",
                              field="--scheduler") from exc
        name = scheduler
    else:
        os.environ.update(WORKER_ENV)  # inherited by the nannies' worker processes, before any import of BLAS there
        with starting:
            try:
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=logging.ERROR, env=dict(WORKER_ENV),
                                       preload=[__name__])
            except Exception:
                # Ctrl-C in a terminal also reaches the workers still starting, before dask_setup, and one that
                # dies of it fails the start: the interruption is what happened.
                if starting.pending:
                    raise KeyboardInterrupt from None
                raise
            client, name = Client(cluster), f"local:{workers}"
    try:
        starting.check()
        yield client, name
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


#: Local worker processes allowed per core. Each worker is one single-threaded process running CPU-bound
#: launches, so more workers than cores only share the cores (and each costs a process, its memory and its
#: semaphores: 500 workers on 2 cores hung the machine); a few per core leave room for workers waiting on I/O.
WORKERS_PER_CORE = 4
#: Address schemes of a Dask scheduler (``distributed.comm``); an address without one is ``tcp``.
_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
#: Seconds to wait for the scheduler's port to answer before a study starts.
_CONNECT_TIMEOUT_S = 5.0


def max_workers() -> int:
    """The most local worker processes a study may start here: :data:`WORKERS_PER_CORE` per core."""
    return WORKERS_PER_CORE * (os.cpu_count() or 1)


def check_workers(workers: int | None, flag: str = "--workers") -> None:
    """Refuse a number of local workers below 1 or above :func:`max_workers` (``None``, the default, is fine).

    Parameters
    ----------
    workers : int or None
        The requested worker processes.
    flag : str
        The option that gave it, for the message.

    Raises
    ------
    EngineError
        Naming the flag, the value and the bound.
    """
    if workers is None:
        return
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise EngineError(f"{flag} = {workers!r}: expected an integer >= 1", field=flag)
    if workers > max_workers():
        raise EngineError(f"{flag} = {workers}: expected at most {max_workers()} worker processes "
                          f"({WORKERS_PER_CORE} per core, {os.cpu_count() or 1} cores here); a larger cluster is "
                          "one of your own, given with --scheduler", field=flag)


def check_scheduler(address: str, flag: str = "--scheduler", connect: bool = True) -> str:
    """Refuse a scheduler address that is not ``[SCHEME://]HOST:PORT``, or (``connect``) whose port does not answer.

    Run before a study writes anything, so that a mistyped or unreachable scheduler leaves no files behind.

    Parameters
    ----------
    address : str
        The address (``tcp://10.0.0.5:8786``).
    flag : str
        Where it came from (``--scheduler`` or ``$CATAPULT_DASK_SCHEDULER``), for the message.
    connect : bool
        Also open (and close) a TCP connection to it.

    Returns
    -------
    str
        ``address`` itself.

    Raises
    ------
    EngineError
        Naming the flag, the address and the expected form, or why the connection failed.
    """
    expected = f"expected [SCHEME://]HOST:PORT with SCHEME one of {', '.join(_SCHEMES)} (tcp://10.0.0.5:8786)"
    text = address.strip()
    parts = urllib.parse.urlsplit(text if "://" in text else f"tcp://{text}")
    try:
        port = parts.port
    except ValueError:
        port = None
    if (parts.scheme not in _SCHEMES or not parts.hostname or port is None or port == 0
            or parts.path not in ("", "/") or parts.query or parts.fragment or parts.username):
        raise EngineError(f"{flag} {address!r}: {expected}", field=flag)
    if connect:
        try:
            socket.create_connection((parts.hostname, port), timeout=_CONNECT_TIMEOUT_S).close()
        except OSError as exc:
            reason = exc.strerror or type(exc).__name__
            raise EngineError(f"{flag} {address}: cannot connect to a Dask scheduler there ({reason}): expected the "
                              "address of a running scheduler", field=flag) from None
    return address


class DeferredInterrupt:
    """Hold Ctrl-C (SIGINT) back until the code asks for it at a point where stopping loses nothing.

    Inside the ``with`` block SIGINT only sets :attr:`pending`; :meth:`check` (between two samples, after the
    block) then runs the handler that was in place before, which raises :class:`KeyboardInterrupt` (Python's
    default handler, or the command line's ``InterruptWatch``). A second SIGINT while one is pending runs
    that handler at once, so that a launch that never ends can still be stopped (its chunk is discarded all the
    same by the next :meth:`check`). Outside the main thread, or when SIGINT is ignored or handled in C, it
    changes nothing.

    Attributes
    ----------
    pending : bool
        A SIGINT arrived and was not delivered by :meth:`check` yet.
    """

    def __init__(self) -> None:
        self.pending = False
        self._previous: Callable[[int, FrameType | None], object] | None = None
        self._installed = False

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        if self.pending and self._previous is not None:
            self._previous(signum, frame)
        self.pending = True

    def __enter__(self) -> DeferredInterrupt:
        previous = signal.getsignal(signal.SIGINT)
        if threading.current_thread() is threading.main_thread() and callable(previous):
            self._previous = previous
            signal.signal(signal.SIGINT, self._handler)
            self._installed = True
        return self

    def __exit__(self, *exc: object) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)  # type: ignore[arg-type]
            self._installed = False

    def check(self) -> None:
        """Deliver a pending SIGINT to the handler that was in place before (which raises, as a rule)."""
        if self.pending and self._previous is not None:
            self.pending = False
            self._previous(signal.SIGINT, None)


def dask_setup(worker: Any) -> None:
    """Ignore SIGINT in a worker process of a local cluster (its preload, run at the worker's start).

    Ctrl-C in a terminal is sent to every process of the foreground group, the workers included; the driving
    process stops the study and closes the cluster, so a worker has nothing to do on it but print tracebacks.

    Parameters
    ----------
    worker : distributed.Worker
        The worker starting (unused).
    """
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
