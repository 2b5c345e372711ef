"""Sweeps of optimisations on Dask: each task solves one powered length's column of the grid, warm-started.

:func:`catapult.optimal_control.sweep.sweep` walks the grid length by length, each target speed starting
from the previous solution. :func:`sweep_on_dask` keeps that chain and distributes the columns: a task takes
one powered length (a contiguous chunk of the grid) and runs the serial sweep over its target speeds on its
worker, building that worker's NLP once; the columns are then joined in grid order. Solver processes, not
threads: IPOPT and MUMPS must not share a process between threads (casadi#3456, #3607).

Each column's NLP is built for its own length, so a point's solution is a (local) optimum of the same
problem as in the serial sweep, equal to it within the solver's tolerance, not bit for bit.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping, Sequence
from typing import Any

from catapult.model.parameters import CatapultConfig, config_from_dict, config_to_dict
from catapult.studies.engine import SCHEDULER_ENV, check_scheduler, check_workers, dask_client

__all__ = ["sweep_on_dask"]


def _column(config_data: Mapping[str, Any], length: float, speeds: Sequence[float],
            options: Mapping[str, Any]) -> Any:
    from catapult.optimal_control.sweep import sweep

    return sweep(config_from_dict(config_data), target_speeds=speeds, powered_lengths=[length], **options)


def sweep_on_dask(config: CatapultConfig | None = None, *, target_speeds: Sequence[float],
                  powered_lengths: Sequence[float] | None = None, workers: int | None = None,
                  scheduler: str | None = None,
                  **options: Any) -> Any:
    """Solve the launch over a grid of target speeds and powered lengths, one column per Dask task.

    Parameters
    ----------
    config : CatapultConfig, optional
        The catapult (defaults when omitted).
    target_speeds : sequence of float
        Release speeds [m/s].
    powered_lengths : sequence of float, optional
        Powered lengths [m], one task each; only the configured ``track.powered_length_m`` by default.
    workers : int, optional
        Local worker processes (default: one per core, at most one per length). Ignored with ``scheduler``.
    scheduler : str, optional
        Address of an existing Dask scheduler; default ``$CATAPULT_DASK_SCHEDULER`` when set.
    **options
        As for :func:`catapult.optimal_control.sweep.sweep` (objective, transcription, solver, N, ...).

    Raises
    ------
    catapult.studies.engine.EngineError
        ``workers`` below 1 or above :func:`~catapult.studies.engine.max_workers`, a malformed scheduler address
        or one whose port does not answer, before any task is submitted.

    Returns
    -------
    catapult.optimal_control.sweep.SweepResult
        Points length-major as in the serial sweep; ``setup_time_s`` and ``solve_time_s`` summed over the
        tasks, ``wall_time_s`` the distributed run's, start-up included.
    """
    from catapult.optimal_control.sweep import SweepResult

    check_workers(workers)
    if scheduler:
        check_scheduler(scheduler)
    elif os.environ.get(SCHEDULER_ENV):
        scheduler = check_scheduler(os.environ[SCHEDULER_ENV], f"${SCHEDULER_ENV}")
    start = time.perf_counter()
    config = config if config is not None else CatapultConfig()
    data = config_to_dict(config)
    lengths = [float(v) for v in (powered_lengths if powered_lengths is not None else
                                  [config.track.powered_length_m])]
    speeds = [float(v) for v in target_speeds]
    count = workers or min(os.cpu_count() or 1, len(lengths))
    with dask_client(count, scheduler or None) as (client, _):
        futures = [client.submit(_column, data, length, speeds, options, pure=False, retries=3) for length in lengths]
        columns = client.gather(futures)
    return SweepResult(tuple(p for c in columns for p in c.points), tuple(speeds), tuple(lengths),
                       sum(c.setup_time_s for c in columns), sum(c.solve_time_s for c in columns),
                       time.perf_counter() - start, columns[0].transcription, columns[0].solver)
