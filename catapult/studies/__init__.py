"""Uncertainty studies of launches (Monte Carlo) on Dask or in-process.

Quick start::

    from catapult.studies import load_study, run_study
    study = load_study("uncertainty.toml")
    result = run_study(study, samples=500, seed=7, out="out/montecarlo", sampling="lhs")
    result.statistics["failure"]["any"]["wilson_ci95"]

Modules: :mod:`~catapult.studies.uncertainty` (the ``[uncertainty]`` and ``[requirements]`` tables),
:mod:`~catapult.studies.sampling` (random, Latin hypercube, Sobol' designs), :mod:`~catapult.studies.montecarlo`
(the study, chunked over Dask, resumable), :mod:`~catapult.studies.statistics` (quantiles, Wilson intervals,
rank correlations), :mod:`~catapult.studies.plots` (figures), :mod:`~catapult.cli.montecarlo`
(``catapult montecarlo``), :mod:`~catapult.studies.engine` (the Dask client: local cluster or existing
scheduler), :mod:`~catapult.studies.sweeps` (sweeps of optimisations, one powered length per task).
"""

from catapult.studies.montecarlo import (
    OUTPUT_COLUMNS,
    SCHEDULER_ENV,
    StudyError,
    StudyResult,
    design_values,
    run_chunk,
    run_study,
)
from catapult.studies.sampling import Sampling, unit_design
from catapult.studies.statistics import summarize, wilson_interval
from catapult.studies.uncertainty import Distribution, Requirements, Study, Uncertain, UncertaintyError, load_study

__all__ = [
    "OUTPUT_COLUMNS",
    "SCHEDULER_ENV",
    "Distribution",
    "Requirements",
    "Sampling",
    "Study",
    "StudyError",
    "StudyResult",
    "Uncertain",
    "UncertaintyError",
    "design_values",
    "load_study",
    "run_chunk",
    "run_study",
    "summarize",
    "unit_design",
    "wilson_interval",
]
