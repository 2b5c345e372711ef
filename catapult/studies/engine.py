"""The Dask engine of the studies: a local cluster started and stopped here, or an existing scheduler.

A local cluster has one single-threaded worker process per core, with BLAS limited to one thread
(:data:`WORKER_ENV`): the parallelism is the processes'. An existing cluster is named by its address
(``tcp://HOST:PORT``) or by ``$CATAPULT_DASK_SCHEDULER``; start its workers the same way
(``OMP_NUM_THREADS=1 dask worker tcp://HOST:PORT --nthreads 1``).
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator
from typing import Any

from catapult.studies.uncertainty import UncertaintyError

__all__ = ["SCHEDULER_ENV", "WORKER_ENV", "EngineError", "dask_client"]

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
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise EngineError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler there: {exc}",
                              field="--scheduler") from exc
        name = scheduler
    else:
        os.environ.update(WORKER_ENV)  # inherited by the nannies' worker processes, before any import of BLAS there
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR, env=dict(WORKER_ENV))
        client, name = Client(cluster), f"local:{workers}"
    try:
        yield client, name
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
