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
import threading
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

from catapult.studies.uncertainty import UncertaintyError

__all__ = ["SCHEDULER_ENV", "WORKER_ENV", "DeferredInterrupt", "EngineError", "dask_client", "dask_setup"]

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
