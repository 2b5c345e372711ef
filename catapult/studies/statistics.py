"""Statistics of a Monte Carlo study: quantiles, means, failure probabilities with Wilson intervals, sensitivities.

- Every numeric output: the number of samples that have it, mean with its normal-theory 95 % interval
  (``mean +- z s / sqrt(n)``), standard deviation, min, max and the quantiles :data:`QUANTILES`.
- Failures: for ``any`` failure and for each failure mode seen, the count ``k`` of ``n`` samples, the
  estimate ``k / n`` and the Wilson score interval (Wilson 1927, "Probable inference, the law of succession,
  and statistical inference"), which stays inside [0, 1] and is usable at ``k = 0``:

  ``centre = (k + z^2/2) / (n + z^2)``, ``half = z / (n + z^2) sqrt(k (n - k) / n + z^2 / 4)``.

- Sensitivities: Spearman's rank correlation (``scipy.stats.spearmanr``) of each numeric output, and of
  the failure indicator, with each uncertain input, over the samples that have the output; monotone
  effects of any shape show up, and the ranking of ``|rho|`` is the tornado chart.
- With the ``saltelli`` design, Sobol' indices (SALib's ``analyze.sobol``: first-order ``S1`` and total
  ``ST`` with their 95 % bootstrap half-widths) of each numeric output that every sample has.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["NUMERIC_OUTPUTS", "QUANTILES", "Z95", "summarize", "wilson_interval"]

#: Quantiles reported for every numeric output.
QUANTILES: tuple[float, ...] = (0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99)
#: The two-sided 95 % standard normal quantile, ``scipy.stats.norm.ppf(0.975)``.
Z95 = 1.959963984540054
#: The per-sample outputs summarised and correlated.
NUMERIC_OUTPUTS: tuple[str, ...] = (
    "release_speed_mps", "release_time_s", "min_gap_m", "min_gap_position_m", "peak_accel_g", "uav_peak_accel_g",
    "pitch_at_release_rad", "uav_height_gain_1s_m", "cart_stop_position_m", "max_thrust_N",
)


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion.

    Parameters
    ----------
    k : int
        Number of successes (here: failing samples), 0 <= k <= n.
    n : int
        Number of trials (>= 1).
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
    z2 = z * z
    centre = (k + z2 / 2.0) / (n + z2)
    half = z / (n + z2) * math.sqrt(k * (n - k) / n + z2 / 4.0)
    # At k = 0 (k = n) the lower (upper) end is exactly 0 (1): the two terms cancel, which rounding would not show.
    lower = 0.0 if k == 0 else max(0.0, centre - half)
    upper = 1.0 if k == n else min(1.0, centre + half)
    return lower, upper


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
              sampling: str | None = None) -> dict[str, Any]:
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
        The design; with ``"saltelli"`` the rows must be the whole design in order, and Sobol' indices are
        added.

    Returns
    -------
    dict
        ``samples``; ``outputs`` {output: description}; ``inputs`` {field: description of the sampled values};
        ``failure`` {``any`` and each mode: count, probability, wilson_ci95}; ``spearman`` {output or
        ``failure``: {field: rho or None}}; with ``study``, ``uncertainty`` and ``requirements``; with the
        ``saltelli`` design, ``sobol`` {output: {``S1``, ``S1_conf``, ``ST``, ``ST_conf``: {field: value}} or
        {``error``: why not}}.
    """
    n = len(rows)
    if n == 0:
        raise ValueError("summarize: no samples")
    modes = sorted({m for r in rows for m in (r["failures"] or "").split(";") if m})
    failed = np.array([r["status"] != "ok" for r in rows], dtype=float)
    failure: dict[str, Any] = {}
    for mode, count in [("any", int(failed.sum()))] + [
            (m, sum(m in (r["failures"] or "").split(";") for r in rows)) for m in modes]:
        lo, hi = wilson_interval(count, n)
        failure[mode] = {"count": count, "probability": count / n, "wilson_ci95": [lo, hi]}
    inputs = {f: _numbers(rows, f) for f in fields}
    outputs = {o: _numbers(rows, o) for o in NUMERIC_OUTPUTS}
    spearman = {o: {f: _spearman(x, y) for f, x in inputs.items()} for o, y in outputs.items()}
    spearman["failure"] = {f: _spearman(x, failed) for f, x in inputs.items()}
    out: dict[str, Any] = {
        "samples": n,
        "outputs": {o: _describe(y) for o, y in outputs.items()},
        "inputs": {f: _describe(x) for f, x in inputs.items()},
        "failure": failure,
        "spearman": spearman,
    }
    if sampling == "saltelli":
        sobol = {}
        for o, y in outputs.items():
            res = _sobol_indices(y, len(fields))
            sobol[o] = res if "error" in res else {k: dict(zip(fields, v, strict=True)) for k, v in res.items()}
        out["sobol"] = sobol
    if study is not None:
        out["uncertainty"] = [u.describe() for u in study.uncertain]
        out["requirements"] = study.requirements.describe()
    return out
