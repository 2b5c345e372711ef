"""Statistics of a Monte Carlo study: quantiles, means, failure probabilities with Wilson intervals, sensitivities.

- Every numeric output: the number of samples that have it, mean with its normal-theory 95 % interval
  (``mean +- z s / sqrt(n)``), standard deviation, min, max and the quantiles :data:`QUANTILES`.
- Outputs constant to the launches' accuracy (:func:`is_round_off`: ``sd <= rtol |mean| + atol`` with the
  integrator's tolerances) are marked ``constant`` and listed in ``constant_outputs``; they get no rank
  correlations and no Sobol' indices (the ranks of integration noise would be "explained" by whatever input
  happens to line up with it), and the figures leave them out.
- Failures: for ``any`` failure and for each failure mode seen, the count ``k`` of ``n`` samples, the
  estimate ``k / n`` and the Wilson score interval (Wilson 1927, "Probable inference, the law of succession,
  and statistical inference"), which stays inside [0, 1] and is usable at ``k = 0``:

  ``centre = (k + z^2/2) / (n + z^2)``, ``half = z / (n + z^2) sqrt(k (n - k) / n + z^2 / 4)``.

  It assumes independent samples (``random``; the stratified ``lhs`` and ``sobol`` designs vary less than
  that, so for them it is conservative). The rows of a ``saltelli`` design are not independent: each base
  point gives a block of ``d + 2`` rows sharing most coordinates, so they fail together. There the interval is
  Wilson's with the effective number of samples ``n / deff`` (Kish's design effect, estimated from the
  ``N`` block proportions; :func:`block_wilson_interval`).
- Sensitivities: Spearman's rank correlation (``scipy.stats.spearmanr``) of each numeric output, and of
  the failure indicator, with each uncertain input, over the samples that have the output; monotone
  effects of any shape show up, and the ranking of ``|rho|`` is the tornado chart.
- With the ``saltelli`` design, Sobol' indices (SALib's ``analyze.sobol``: first-order ``S1`` and total
  ``ST`` with their 95 % bootstrap half-widths ``S1_conf``, ``ST_conf``, computed by resampling the base
  points, hence valid for the design) of each numeric output that every sample has; ``S1_unresolved`` and
  ``ST_unresolved`` flag the indices whose interval ``S +- conf`` is wider than the index itself
  (``conf >= |S|``: it reaches zero, so the estimate does not tell the input's effect from none).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["NUMERIC_OUTPUTS", "QUANTILES", "RELEASE_SPEED_TOLERANCE_MPS", "Z95", "block_wilson_interval",
           "is_round_off", "quantile_interval", "summarize", "wilson_interval"]

#: Quantiles reported for every numeric output.
QUANTILES: tuple[float, ...] = (0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99)
#: The two-sided 95 % standard normal quantile, ``scipy.stats.norm.ppf(0.975)``.
Z95 = 1.959963984540054
#: The per-sample outputs summarised and correlated.
NUMERIC_OUTPUTS: tuple[str, ...] = (
    "release_speed_mps", "release_time_s", "release_position_m", "min_gap_m", "min_gap_position_m",
    "min_clearance_m", "peak_accel_g", "uav_peak_accel_g", "pitch_at_release_rad", "uav_pitch_at_release_rad",
    "uav_airspeed_at_release_mps", "uav_height_gain_1s_m", "cart_stop_position_m", "cart_stop_time_s",
    "max_thrust_N", "release_speed_error_mps", "thrust_margin_used",
)
#: Tolerance of the release-speed requirement of a closed-loop study [m/s] (``release_speed_error``).
RELEASE_SPEED_TOLERANCE_MPS = 0.05


def wilson_interval(k: float, n: float, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion.

    Parameters
    ----------
    k : float
        Number of successes (here: failing samples), 0 <= k <= n.
    n : float
        Number of trials (>= 1); both may be effective counts (:func:`block_wilson_interval`).
    z : float
        Standard normal quantile of the confidence level (1.96 for 95 %).

    Returns
    -------
    tuple of float
        ``(lower, upper)``, within [0, 1].

    Raises
    ------
    ValueError
        When ``n < 1`` or ``k`` is outside [0, n].
    """
    if n < 1 or not 0 <= k <= n:
        raise ValueError(f"wilson_interval: expected 0 <= k <= n and n >= 1, got k = {k}, n = {n}")
    # k and n may be effective (non-integer) counts: block_wilson_interval passes p n_eff and n_eff.
    z2 = z * z
    centre = (k + z2 / 2.0) / (n + z2)
    half = z / (n + z2) * math.sqrt(k * (n - k) / n + z2 / 4.0)
    # At k = 0 (k = n) the lower (upper) end is exactly 0 (1): the two terms cancel, which rounding would not show.
    lower = 0.0 if k == 0 else max(0.0, centre - half)
    upper = 1.0 if k == n else min(1.0, centre + half)
    return lower, upper


def block_wilson_interval(failed: np.ndarray, block: int, z: float = Z95) -> tuple[tuple[float, float], float]:
    """Wilson interval of a proportion estimated from blocks of correlated samples (a ``saltelli`` design).

    The ``n = N m`` samples form ``N`` independent blocks of ``m`` consecutive rows. The estimate is still
    ``p = k / n``, but its variance is that of the mean of the ``N`` block proportions ``p_j``,
    ``s_b^2 / N`` (``s_b`` their sample standard deviation), not ``p (1 - p) / n``. Their ratio is Kish's
    design effect ``deff``, and the interval is Wilson's with the effective sample size
    ``n_eff = n / deff = p (1 - p) N / s_b^2`` (the approach of Korn and Graubard 1998, "Confidence intervals
    for proportions with small expected number of positive counts estimated from survey data"). ``n_eff`` is
    kept within ``[N, n]``: between one independent sample per block (rows of a block failing all together)
    and independent rows; with ``k = 0`` or ``k = n`` the blocks carry no estimate of it and ``N`` is used.

    Parameters
    ----------
    failed : numpy.ndarray
        The indicator (0 or 1) of every sample, in design order, shape ``(N m,)``.
    block : int
        Rows per block ``m`` (``d + 2`` for a Saltelli design of ``d`` inputs).
    z : float
        Standard normal quantile of the confidence level.

    Returns
    -------
    tuple
        ``((lower, upper), n_eff)``.

    Raises
    ------
    ValueError
        When the number of samples is not a positive multiple of ``block``.
    """
    x = np.asarray(failed, dtype=float)
    if block < 1 or x.size == 0 or x.size % block:
        raise ValueError(f"block_wilson_interval: {x.size} samples do not form blocks of {block}")
    n, blocks = x.size, x.size // block
    p = float(x.mean())
    s2 = float(np.var(x.reshape(blocks, block).mean(axis=1), ddof=1)) if blocks > 1 else 0.0
    if p in (0.0, 1.0) or blocks < 2:
        n_eff = float(blocks)
    else:
        n_eff = float(n) if s2 == 0.0 else min(float(n), max(float(blocks), p * (1.0 - p) * blocks / s2))
    k = round(p * n) if n_eff == n else p * n_eff  # exact k at the plain-Wilson end (its k = 0, n ends)
    return wilson_interval(k, n_eff, z), n_eff


def quantile_interval(x: np.ndarray, q: float, confidence: float = 0.95) -> tuple[float, float, float]:
    """The ``q`` quantile of the sample ``x`` and its distribution-free confidence interval.

    The interval is ``[x_(l), x_(u)]`` of the order statistics whose ranks bracket ``q n`` with binomial
    probability at least ``confidence``: ``P(l <= B < u) >= confidence`` for ``B ~ Binomial(n, q)``
    (e.g. Hahn and Meeker, "Statistical Intervals", section 5.2), ranks from
    :func:`scipy.stats.binom.ppf`. A rank beyond the sample gives an infinite end.

    Parameters
    ----------
    x : numpy.ndarray
        The sample (finite values).
    q : float
        The quantile, in (0, 1).
    confidence : float
        The interval's coverage.

    Returns
    -------
    tuple of float
        ``(quantile, low, high)``: :func:`numpy.quantile` (linear), then the interval.
    """
    from scipy.stats import binom

    x = np.sort(np.asarray(x, dtype=float))
    n = len(x)
    alpha = 1.0 - confidence
    lo_rank = int(binom.ppf(alpha / 2, n, q))            # x_(l), 1-based l = lo_rank: P(B < l) <= alpha / 2
    hi_rank = int(binom.ppf(1 - alpha / 2, n, q)) + 1    # x_(u): P(B >= u) <= alpha / 2
    low = float(x[lo_rank - 1]) if lo_rank >= 1 else -math.inf
    high = float(x[hi_rank - 1]) if hi_rank <= n else math.inf
    return float(np.quantile(x, q)), low, high


def _release_speed_error(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """The 99 % quantile of ``|release_speed_error_mps|`` with its 95 % interval, and the share of launches
    within :data:`RELEASE_SPEED_TOLERANCE_MPS` (Wilson interval), over the launches that released."""
    errors = np.abs(_numbers(rows, "release_speed_error_mps"))
    errors = errors[np.isfinite(errors)]
    if errors.size == 0:
        return None
    quantile, low, high = quantile_interval(errors, 0.99)
    within = int(np.sum(errors <= RELEASE_SPEED_TOLERANCE_MPS))
    return {"released": int(errors.size), "abs_quantile_0.99_mps": quantile,
            "abs_quantile_0.99_ci95_mps": [low if math.isfinite(low) else None, high if math.isfinite(high) else None],
            "tolerance_mps": RELEASE_SPEED_TOLERANCE_MPS, "within_tolerance": within,
            "within_tolerance_probability": within / len(rows), "within_tolerance_wilson_ci95":
            list(wilson_interval(within, len(rows))), "controller": _controller_cost(rows)}


def _controller_cost(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """The controller's worst computation time of one sample over the launches [s], its deadline misses and
    solver failures (samples, summed over the launches); None when no controller flew."""
    worst = _numbers(rows, "controller_max_compute_s")
    worst = worst[np.isfinite(worst)]
    if worst.size == 0:
        return None
    return {"max_compute_s": float(np.max(worst)),
            "deadline_misses": int(np.nansum(_numbers(rows, "controller_deadline_misses"))),
            "failures": int(np.nansum(_numbers(rows, "controller_failures")))}


def is_round_off(sd: float, mean: float, rtol: float, atol: float) -> bool:
    """Whether an output's spread over the study is below the accuracy the launches are computed to.

    The adaptive integrators keep each state's local error below ``rtol |y| + atol`` (SUNDIALS' error weight);
    outputs computed from those states carry errors of that size, which change from one sample to the next as
    the step sequence does. A standard deviation ``sd <= rtol |mean| + atol`` is therefore integration noise,
    not an effect of the inputs: in a constant-acceleration launch the release speed ``sqrt(2 a L)`` spreads by
    about 1e-11 relative over inputs that do not change it, 1000 times below ``rtol = 1e-8``, while any effect
    an input really has is resolved to ``rtol`` by the same launches. A fixed-step integrator is no more
    accurate than that.

    Parameters
    ----------
    sd, mean : float
        The output's sample standard deviation and mean, in its unit.
    rtol, atol : float
        The launches' relative and absolute tolerances (:class:`catapult.simulate.options.SimulationOptions`).
    """
    return sd <= rtol * abs(mean) + atol


def _numbers(rows: Sequence[Mapping[str, Any]], name: str) -> np.ndarray:
    return np.array([np.nan if r.get(name) is None else float(r[name]) for r in rows], dtype=float)


def _describe(x: np.ndarray) -> dict[str, Any]:
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"n": 0}
    sd = float(np.std(x, ddof=1)) if x.size > 1 else 0.0
    mean = float(np.mean(x))
    half = Z95 * sd / math.sqrt(x.size)
    return {"n": int(x.size), "mean": mean, "mean_ci95": [mean - half, mean + half], "sd": sd,
            "min": float(np.min(x)), "max": float(np.max(x)),
            "quantiles": {f"{q:g}": float(np.quantile(x, q)) for q in QUANTILES}}


def _spearman(x: np.ndarray, y: np.ndarray) -> float | None:
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3 or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
        return None
    from scipy import stats  # imported when a study's statistics are computed, not with the command line

    return float(stats.spearmanr(x[ok], y[ok]).statistic)


def _sobol_indices(y: np.ndarray, d: int, seed: int = 0) -> dict[str, Any]:
    if not np.all(np.isfinite(y)):
        return {"error": f"{int(np.sum(~np.isfinite(y)))} samples lack this output (failed launches)"}
    if np.ptp(y) == 0:
        return {"error": "the output does not vary"}
    from SALib.analyze import sobol

    from catapult.studies.sampling import saltelli_problem

    res = sobol.analyze(saltelli_problem(d), y, calc_second_order=False, seed=seed)
    return {key: [float(v) for v in res[key]] for key in ("S1", "S1_conf", "ST", "ST_conf")}


def summarize(rows: Sequence[Mapping[str, Any]], fields: Sequence[str], study: Any | None = None,
              sampling: str | None = None, *, rtol: float | None = None, atol: float | None = None
              ) -> dict[str, Any]:
    """The statistics of a study's rows (``statistics.json``).

    Parameters
    ----------
    rows : sequence of mapping
        One row per sample (``status``, ``failures``, the fields and the numeric outputs).
    fields : sequence of str
        The uncertain fields.
    study : Study, optional
        When given, its uncertain fields' distributions and requirements are recorded too.
    sampling : str, optional
        The design; with ``"saltelli"`` the rows must be the whole design in order: the failure intervals
        account for its blocks (:func:`block_wilson_interval`) and Sobol' indices are added.
    rtol, atol : float, optional
        The launches' integrator tolerances, for :func:`is_round_off` (default: those of
        :class:`catapult.simulate.options.SimulationOptions`, which the studies' launches use).

    Returns
    -------
    dict
        ``samples``; ``outputs`` {output: description, with ``constant`` and the ``round_off_sd`` it was
        compared with}; ``constant_outputs`` (names) and ``round_off`` (the rule and tolerances); ``inputs``
        {field: description of the sampled values}; ``failure`` {``any`` and each mode: count, probability,
        wilson_ci95, effective_samples}; ``spearman`` {output or ``failure``: {field: rho or None}}, constant
        outputs left out; ``release_speed_error`` when the rows have ``release_speed_error_mps`` (a study with a
        controller choice): the 99 % quantile of its magnitude with a 95 % interval (:func:`quantile_interval`)
        and the share within :data:`RELEASE_SPEED_TOLERANCE_MPS`, and ``controller`` (the worst computation time
        of one sample, the deadline misses and solver failures; None open loop); with ``study``, ``uncertainty`` and
        ``requirements``; with the ``saltelli`` design,
        ``sobol`` {output: {``S1``, ``S1_conf``, ``S1_unresolved``, ``ST``, ``ST_conf``, ``ST_unresolved``:
        {field: value}} or {``error``: why not}}, constant outputs left out.
    """
    n = len(rows)
    if n == 0:
        raise ValueError("summarize: no samples")
    if rtol is None or atol is None:
        from catapult.simulate.options import SimulationOptions

        defaults = SimulationOptions()
        rtol = defaults.rtol if rtol is None else rtol
        atol = defaults.atol if atol is None else atol
    modes = sorted({m for r in rows for m in (r["failures"] or "").split(";") if m})
    failed = np.array([r["status"] != "ok" for r in rows], dtype=float)
    failure: dict[str, Any] = {}
    for mode, indicator in [("any", failed)] + [
            (m, np.array([m in (r["failures"] or "").split(";") for r in rows], dtype=float)) for m in modes]:
        count = int(indicator.sum())
        if sampling == "saltelli":
            (lo, hi), n_eff = block_wilson_interval(indicator, len(fields) + 2)
        else:
            (lo, hi), n_eff = wilson_interval(count, n), float(n)
        failure[mode] = {"count": count, "probability": count / n, "wilson_ci95": [lo, hi],
                         "effective_samples": n_eff}
    inputs = {f: _numbers(rows, f) for f in fields}
    outputs = {o: _numbers(rows, o) for o in NUMERIC_OUTPUTS}
    described = {o: _describe(y) for o, y in outputs.items()}
    for d in described.values():
        if d["n"] > 1:
            d["round_off_sd"] = rtol * abs(d["mean"]) + atol
            d["constant"] = is_round_off(d["sd"], d["mean"], rtol, atol)
    constant = [o for o, d in described.items() if d.get("constant")]
    varying = {o: y for o, y in outputs.items() if o not in constant}
    spearman = {o: {f: _spearman(x, y) for f, x in inputs.items()} for o, y in varying.items()}
    spearman["failure"] = {f: _spearman(x, failed) for f, x in inputs.items()}
    out: dict[str, Any] = {
        "samples": n,
        "outputs": described,
        "constant_outputs": constant,
        "round_off": {"rule": "sd <= rtol |mean| + atol", "rtol": rtol, "atol": atol},
        "inputs": {f: _describe(x) for f, x in inputs.items()},
        "failure": failure,
        "spearman": spearman,
    }
    if sampling == "saltelli":
        sobol = {}
        for o, y in varying.items():
            res = _sobol_indices(y, len(fields))
            if "error" in res:
                sobol[o] = res
                continue
            sobol[o] = {k: dict(zip(fields, v, strict=True)) for k, v in res.items()}
            for index in ("S1", "ST"):
                sobol[o][f"{index}_unresolved"] = {f: sobol[o][f"{index}_conf"][f] >= abs(sobol[o][index][f])
                                                   for f in fields}
        out["sobol"] = sobol
    error = _release_speed_error(rows)
    if error is not None:
        out["release_speed_error"] = error
    if study is not None:
        out["uncertainty"] = [u.describe() for u in study.uncertain]
        out["requirements"] = study.requirements.describe()
    return out
