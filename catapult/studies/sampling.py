"""Sampling designs on the unit cube: plain random, Latin hypercube, Sobol'; reproducible from one seed.

A design is an ``(n, d)`` array of points in [0, 1)^d; :meth:`catapult.studies.uncertainty.Uncertain.ppf`
maps column ``j`` to the ``j``-th uncertain field. Reproducibility does not depend on how the work is split:

- ``random``: sample ``i`` draws its ``d`` coordinates from its own stream,
  ``numpy.random.SeedSequence(seed, spawn_key=(i,))`` (the ``i``-th child of ``SeedSequence(seed).spawn``),
  so any sample can be regenerated alone, in any process, in any order;
- ``saltelli``: the design of Saltelli's estimators of Sobol' sensitivity indices (SALib, optional:
  ``pip install SALib``): ``n = N (d + 2)`` points built from a scrambled Sobol' base of ``N`` points, so that
  :func:`catapult.studies.statistics.summarize` can report first-order and total Sobol' indices;
- ``lhs`` and ``sobol``: the design couples the samples (strata, digital nets), so it is generated whole
  from ``seed`` (``scipy.stats.qmc.LatinHypercube``, scrambled ``scipy.stats.qmc.Sobol``) and then indexed.
  Sobol' points are taken as the first ``n`` of the ``2^ceil(log2 n)`` points of the net.

The whole design is built in the process that drives the study, before any launch: workers receive values,
never seeds, so 1, 2 or 64 workers see the same numbers.
"""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np

__all__ = ["Sampling", "saltelli_problem", "unit_design"]


class Sampling(StrEnum):
    """Sampling design (``--sampling``).

    Attributes
    ----------
    RANDOM
        Independent uniform points, one random stream per sample index.
    LHS
        Latin hypercube: each column's ``n`` strata hit once.
    SOBOL
        Scrambled Sobol' sequence (low discrepancy).
    SALTELLI
        Saltelli's design for Sobol' indices (needs SALib; ``n`` a multiple of ``d + 2``).
    """

    RANDOM = "random"
    LHS = "lhs"
    SOBOL = "sobol"
    SALTELLI = "saltelli"


def _random_point(seed: int, index: int, d: int) -> np.ndarray:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,))).random(d)


def unit_design(n: int, d: int, seed: int, sampling: Sampling | str = Sampling.RANDOM) -> np.ndarray:
    """The ``(n, d)`` design of a study on the unit cube.

    Parameters
    ----------
    n : int
        Number of samples (>= 1).
    d : int
        Number of uncertain fields (>= 1).
    seed : int
        The study's seed (>= 0).
    sampling : Sampling or str
        ``random``, ``lhs`` or ``sobol``.

    Returns
    -------
    numpy.ndarray
        Points in [0, 1), row ``i`` for sample ``i``.

    Raises
    ------
    ValueError
        On ``n < 1``, ``d < 1`` or a negative seed; for ``saltelli``, ``n`` not a multiple of ``d + 2``.
    ImportError
        For ``saltelli`` without SALib.
    """
    kind = Sampling(sampling)
    if n < 1 or d < 1:
        raise ValueError(f"a design needs n >= 1 samples and d >= 1 fields, got n = {n}, d = {d}")
    if seed < 0:
        raise ValueError(f"seed = {seed}: expected an integer >= 0")
    if kind is Sampling.RANDOM:
        return np.vstack([_random_point(seed, i, d) for i in range(n)])
    if kind is Sampling.SALTELLI:
        return _saltelli(n, d, seed)
    from scipy.stats import qmc  # imported when a design is drawn, not with the command line

    rng = np.random.default_rng(np.random.SeedSequence(seed))
    if kind is Sampling.LHS:
        return qmc.LatinHypercube(d, rng=rng).random(n)
    return qmc.Sobol(d, scramble=True, rng=rng).random_base2(max(0, math.ceil(math.log2(n))))[:n]


def saltelli_problem(d: int) -> dict:
    """SALib's problem description of ``d`` inputs on the unit cube (``x0``, ``x1``, ...).

    Parameters
    ----------
    d : int
        Number of inputs.
    """
    return {"num_vars": d, "names": [f"x{j}" for j in range(d)], "bounds": [[0.0, 1.0]] * d}


def _saltelli(n: int, d: int, seed: int) -> np.ndarray:
    if n % (d + 2):
        base = max(1, round(n / (d + 2)))
        raise ValueError(f"a saltelli design of {d} fields needs N (d + 2) = N x {d + 2} samples, got {n}; "
                         f"for example {base * (d + 2)}")
    from SALib.sample import sobol as saltelli

    unit = saltelli.sample(saltelli_problem(d), n // (d + 2), calc_second_order=False, scramble=True,
                           seed=np.random.default_rng(np.random.SeedSequence(seed)))
    return np.minimum(unit, 1.0 - 2.0**-53)
