"""Fit of the zero-field-cooled levitation law to the packaged reference data, and its NumPy mirror.

The paper (section 7) says only that "the smaller the gap, the greater the force" and names flux pinning
as future work (section 9). The levitation law of this toolkit is derived and documented in
:mod:`derivation.levitation`; this module supplies its one measured ingredient, the zero-field-cooled (ZFC)
force of one reference disc,

    F_zfc(h) = A exp(-h / lam),

fitted to ``catapult/data/levitation_force_vs_gap.csv`` (J. Wang and S. Wang, *High Temperature
Superconducting Magnetic Levitation*, De Gruyter 2017, Table 6.1: a 30 mm x 17 mm YBCO disc over a 1.2 T
NdFeB guideway, 77 K), and NumPy versions of the container law for initial conditions and tests (the
simulated model itself uses the functions generated from the SymPy derivation).

Fitting method (:func:`fit_zfc`): a log-linear least-squares line ``ln F = ln A - h / lam`` gives the start,
then Levenberg-Marquardt on the absolute residual ``A exp(-h_i / lam) - F_i`` (Marquardt scaling, steps in
relative parameter units) until the undamped Gauss-Newton step is below 1e-14 relative in both parameters.

NumPy only; nothing is printed.
"""

from __future__ import annotations

import csv
import functools
import io
import math
from dataclasses import dataclass
from importlib import resources

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "REFERENCE_DATA",
    "LevitationFit",
    "container_force_scale",
    "fit_zfc",
    "lateral_force",
    "load_reference_data",
    "potential",
    "reference_fit",
    "static_gap",
    "vertical_force",
    "vertical_stiffness",
    "zfc_force",
]

#: Packaged reference data: ``catapult/data/<REFERENCE_DATA>`` (columns ``gap_mm,force_N``).
REFERENCE_DATA = "levitation_force_vs_gap.csv"

#: Convergence threshold on the relative Gauss-Newton step (brief: 1e-14, about 45 machine epsilons).
STEP_TOLERANCE = 1e-14
#: Relative change of the cost accepted as rounding noise (a few hundred machine epsilons).
COST_NOISE = 1e-13
#: Iteration limit of the Levenberg-Marquardt loop (the reference data converge in about ten).
MAX_ITERATIONS = 200


@dataclass(frozen=True)
class LevitationFit:
    """Result of fitting ``F(h) = A exp(-h / lam)`` to measured forces.

    Attributes
    ----------
    reference_force_N : float
        A [N], the force extrapolated to zero gap.
    decay_length_m : float
        lam [m], the decay length of the force.
    rms_residual_N : float
        Root-mean-square of ``A exp(-h_i / lam) - F_i`` [N].
    max_relative_residual : float
        Largest ``|A exp(-h_i / lam) - F_i| / |F_i|`` [-].
    n_points : int
        Number of measurements fitted.
    iterations : int
        Levenberg-Marquardt iterations used.
    covariance : tuple of tuple of float
        Asymptotic covariance of ``(A [N], lam [m])`` at the optimum, ``s^2 (J^T J)^-1`` with ``J`` the
        Jacobian of the residuals in absolute units and ``s^2 = sum r^2 / (n - 2)`` the residual variance
        (the estimate ``scipy.optimize.curve_fit`` reports as ``pcov``); zeros when ``n <= 2``.
    """

    reference_force_N: float
    decay_length_m: float
    rms_residual_N: float
    max_relative_residual: float
    n_points: int
    iterations: int = 0
    covariance: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))

    @property
    def standard_errors(self) -> tuple[float, float]:
        """Standard errors of ``A`` [N] and ``lam`` [m]: square roots of the covariance's diagonal."""
        return math.sqrt(self.covariance[0][0]), math.sqrt(self.covariance[1][1])

    @property
    def correlation(self) -> float:
        """Correlation coefficient of the estimates of ``A`` and ``lam`` [-] (0 when undefined)."""
        sa, sl = self.standard_errors
        return self.covariance[0][1] / (sa * sl) if sa > 0 and sl > 0 else 0.0

    def force(self, gap_m: ArrayLike) -> np.ndarray:
        """The fitted ZFC force [N] at ``gap_m`` [m].

        Parameters
        ----------
        gap_m : array_like
            Gap [m].
        """
        return zfc_force(gap_m, self.reference_force_N, self.decay_length_m)


def _validated(gaps_m: ArrayLike, forces_N: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    h = np.asarray(gaps_m, dtype=float)
    f = np.asarray(forces_N, dtype=float)
    if h.ndim != 1 or f.shape != h.shape:
        raise ValueError(f"gaps and forces must be 1-D of equal length, got shapes {h.shape} and {f.shape}")
    if h.size < 2 or np.unique(h).size < 2:
        raise ValueError(f"need at least two distinct gaps to fit two parameters, got {h.size} points")
    if not (np.all(np.isfinite(h)) and np.all(np.isfinite(f))):
        raise ValueError("gaps and forces must be finite")
    if np.any(f <= 0.0):
        raise ValueError(f"forces must be positive (repulsive) for an exponential fit, got min {f.min()} N")
    return h, f


def fit_zfc(gaps_m: ArrayLike, forces_N: ArrayLike) -> LevitationFit:
    """Least-squares fit of the ZFC law ``F(h) = A exp(-h / lam)`` to measured forces.

    Parameters
    ----------
    gaps_m : array_like, shape (n,)
        Gaps h [m].
    forces_N : array_like, shape (n,)
        Measured forces [N], all positive.

    Returns
    -------
    LevitationFit
        ``A`` [N], ``lam`` [m] minimising the sum of squared absolute residuals, and the residuals.

    Raises
    ------
    ValueError
        On malformed data, or data that do not decay with the gap.
    RuntimeError
        When Levenberg-Marquardt does not converge (message gives the iteration count).
    """
    h, f = _validated(gaps_m, forces_N)
    slope, intercept = np.polyfit(h, np.log(f), 1)
    if not slope < 0.0:
        raise ValueError(f"forces do not decrease with the gap (log-linear slope {slope:.6g} 1/m)")
    x = np.array([math.exp(intercept), -1.0 / slope])

    def residual(p: np.ndarray) -> np.ndarray:
        return p[0] * np.exp(-h / p[1]) - f

    mu = 1e-3
    r = residual(x)
    cost = float(r @ r)
    for iteration in range(1, MAX_ITERATIONS + 1):
        e = np.exp(-h / x[1])
        # Jacobian in relative parameter units: d r / d(ln A), d r / d(ln lam).
        js = np.column_stack([x[0] * e, x[0] * e * h / x[1]])
        step_gn = np.linalg.lstsq(js, -r, rcond=None)[0]
        if float(np.max(np.abs(step_gn))) < STEP_TOLERANCE:
            rms = math.sqrt(cost / h.size)
            jac = np.column_stack([e, x[0] * e * h / x[1] ** 2])
            cov = (cost / (h.size - 2) * np.linalg.inv(jac.T @ jac)) if h.size > 2 else np.zeros((2, 2))
            return LevitationFit(
                reference_force_N=float(x[0]),
                decay_length_m=float(x[1]),
                rms_residual_N=rms,
                max_relative_residual=float(np.max(np.abs(r) / np.abs(f))),
                n_points=int(h.size),
                iterations=iteration,
                covariance=((float(cov[0, 0]), float(cov[0, 1])), (float(cov[1, 0]), float(cov[1, 1]))),
            )
        d = np.sqrt(np.sum(js * js, axis=0))
        while True:
            a = np.vstack([js, np.diag(math.sqrt(mu) * d)])
            b = np.concatenate([-r, np.zeros(2)])
            step = np.linalg.lstsq(a, b, rcond=None)[0]
            trial = x * (1.0 + step)
            if trial[1] > 0.0:
                r_trial = residual(trial)
                cost_trial = float(r_trial @ r_trial)
                # Accept a decrease, or a change within rounding of the cost (near the minimum a step of
                # 1e-11 changes the cost by ~1e-22 relative, far below its ~1e-16 evaluation noise).
                if cost_trial <= cost * (1.0 + COST_NOISE):
                    x, r, cost = trial, r_trial, cost_trial
                    mu = max(mu / 3.0, 1e-15)
                    break
            mu *= 4.0
            if mu > 1e15:
                raise RuntimeError(
                    f"Levenberg-Marquardt stalled after {iteration} iterations (damping {mu:.3g}, "
                    f"A = {x[0]:.10g} N, lam = {x[1]:.10g} m)"
                )
    raise RuntimeError(
        f"Levenberg-Marquardt did not converge in {MAX_ITERATIONS} iterations "
        f"(last relative Gauss-Newton step {float(np.max(np.abs(step_gn))):.3g} > {STEP_TOLERANCE})"
    )


def load_reference_data() -> tuple[np.ndarray, np.ndarray]:
    """The packaged ZFC reference measurements.

    Returns
    -------
    gaps_m : numpy.ndarray
        Gaps [m] (the file is in mm).
    forces_N : numpy.ndarray
        Levitation force of one 30 mm x 17 mm reference disc [N].
    """
    text = resources.files("catapult").joinpath("data", REFERENCE_DATA).read_text(encoding="utf-8")
    rows = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    reader = csv.DictReader(io.StringIO("\n".join(rows)))
    if reader.fieldnames is None or set(reader.fieldnames) != {"gap_mm", "force_N"}:
        raise ValueError(f"{REFERENCE_DATA}: expected columns gap_mm,force_N, got {reader.fieldnames}")
    gaps, forces = [], []
    for row in reader:
        gaps.append(float(row["gap_mm"]) * 1e-3)
        forces.append(float(row["force_N"]))
    return np.array(gaps), np.array(forces)


@functools.cache
def reference_fit() -> LevitationFit:
    """:func:`fit_zfc` of :func:`load_reference_data`, computed once."""
    return fit_zfc(*load_reference_data())


# -- NumPy mirror of derivation.levitation ------------------------------------------------------------------


def zfc_force(gap_m: ArrayLike, reference_force_N: float, decay_length_m: float) -> np.ndarray:
    """ZFC reference law ``A exp(-h / lam)`` [N] at gap ``h`` [m].

    Parameters
    ----------
    gap_m : array_like
        Gap h [m].
    reference_force_N : float
        A, the zero-gap force [N].
    decay_length_m : float
        Decay length lam [m].
    """
    return reference_force_N * np.exp(-np.asarray(gap_m, dtype=float) / decay_length_m)


def container_force_scale(
    n_discs: float,
    disc_diameter_m: float,
    disc_thickness_m: float,
    reference_diameter_m: float,
    reference_thickness_m: float,
    field_factor: float,
) -> float:
    """Dimensionless ``A_c / A = n (d / d_ref)^2 (t / t_ref) field_factor`` (see :mod:`derivation.levitation`).

    Parameters
    ----------
    n_discs : float
        Discs per container [-].
    disc_diameter_m, disc_thickness_m : float
        Diameter and thickness of one disc of the cart [m].
    reference_diameter_m, reference_thickness_m : float
        Diameter and thickness of the reference disc of the data [m].
    field_factor : float
        Guideway-field factor of the rails relative to the reference guideway [-].
    """
    return (
        n_discs
        * (disc_diameter_m / reference_diameter_m) ** 2
        * (disc_thickness_m / reference_thickness_m)
        * field_factor
    )


def _decay(gap_m: np.ndarray, length_m: float, order: int) -> np.ndarray:
    """``d^order/dh^order`` of ``exp(-h / l)`` for ``h >= 0``, of its quadratic Taylor polynomial below."""
    h = np.asarray(gap_m, dtype=float)
    x = h / length_m
    above = np.exp(-np.maximum(x, 0.0)) * (-1.0 / length_m) ** order
    below = (1.0 - x + 0.5 * x * x, (-1.0 + x) / length_m, np.full_like(x, 1.0 / length_m**2))[order]
    return np.where(h >= 0.0, above, below)


def _guidance(offset_m: ArrayLike, decay_length_m: float, lateral_coefficient: float) -> np.ndarray:
    """``g(dy) = exp(-c_lat dy^2 / (8 lam^2))`` [-], the lateral weakening of the frozen image."""
    dy = np.asarray(offset_m, dtype=float)
    return np.exp(-lateral_coefficient * dy * dy / (8.0 * decay_length_m**2))


def _u_derivative(order: int, gap_m: ArrayLike, offset_m: ArrayLike, container_force_N: float,
                  decay_length_m: float, cooling_height_m: float, lateral_coefficient: float) -> np.ndarray:
    """``d^order U / dh^order`` of the container potential (:func:`potential`), ``order`` 0 to 2."""
    lam = decay_length_m
    frozen = 2.0 * lam * container_force_N * math.exp(-cooling_height_m / (2.0 * lam))
    return container_force_N * lam * _decay(gap_m, lam, order) - frozen * _decay(gap_m, 2.0 * lam, order) * (
        _guidance(offset_m, lam, lateral_coefficient))


def potential(
    gap_m: ArrayLike,
    offset_m: ArrayLike,
    container_force_N: float,
    decay_length_m: float,
    cooling_height_m: float,
    lateral_coefficient: float,
) -> np.ndarray:
    """Elastic potential energy ``U(h, dy)`` [J] of one container (see :mod:`derivation.levitation`).

    ``U = A_c lam e^{-h/lam} - 2 lam A_c e^{-(h + h_fc)/(2 lam)} exp(-c_lat dy^2 / (8 lam^2))`` for
    ``h >= 0``; below the rail top each exponential in ``h`` is its quadratic Taylor polynomial at 0.

    Parameters
    ----------
    gap_m : array_like
        Gap h [m] (negative: below the rail top, the continuation).
    offset_m : array_like
        Lateral offset dy from the rail centre line [m].
    container_force_N : float
        Container coefficient A_c [N].
    decay_length_m : float
        Decay length lam [m].
    cooling_height_m : float
        Field-cooling height h_fc [m].
    lateral_coefficient : float
        Lateral coefficient c_lat [-].
    """
    return _u_derivative(0, gap_m, offset_m, container_force_N, decay_length_m, cooling_height_m,
                         lateral_coefficient)


def vertical_force(
    gap_m: ArrayLike,
    container_force_N: float,
    decay_length_m: float,
    cooling_height_m: float,
    offset_m: ArrayLike = 0.0,
    lateral_coefficient: float = 0.0,
) -> np.ndarray:
    """Field-cooled levitation force of one container [N], positive away from the rail: ``-dU/dh``.

    ``F_z(h) = A_c [exp(-h / lam) - exp(-(h + h_fc) / (2 lam))]`` on the centre line (``offset_m = 0``) for
    ``h >= 0``; the frozen term is weighted by ``g(dy)`` off the centre line.

    Parameters
    ----------
    gap_m : array_like
        Gap h [m] (negative: below the rail top, the continuation).
    container_force_N : float
        Container coefficient A_c [N].
    decay_length_m : float
        Decay length lam [m].
    cooling_height_m : float
        Field-cooling height h_fc [m].
    offset_m : array_like
        Lateral offset dy from the rail centre line [m] (0 by default).
    lateral_coefficient : float
        Lateral coefficient c_lat [-] (0 by default).
    """
    return -_u_derivative(1, gap_m, offset_m, container_force_N, decay_length_m, cooling_height_m,
                          lateral_coefficient)


def vertical_stiffness(
    gap_m: ArrayLike,
    container_force_N: float,
    decay_length_m: float,
    cooling_height_m: float,
    offset_m: ArrayLike = 0.0,
    lateral_coefficient: float = 0.0,
) -> np.ndarray:
    """Vertical stiffness ``-dF_z/dh = d^2U/dh^2`` [N/m] of one container.

    Parameters
    ----------
    gap_m : array_like
        Gap h [m] (negative: below the rail top, the continuation).
    container_force_N : float
        Container coefficient A_c [N].
    decay_length_m : float
        Decay length lam [m].
    cooling_height_m : float
        Field-cooling height h_fc [m].
    offset_m : array_like
        Lateral offset dy from the rail centre line [m] (0 by default).
    lateral_coefficient : float
        Lateral coefficient c_lat [-] (0 by default).
    """
    return _u_derivative(2, gap_m, offset_m, container_force_N, decay_length_m, cooling_height_m,
                         lateral_coefficient)


def lateral_force(
    gap_m: ArrayLike,
    offset_m: ArrayLike,
    container_force_N: float,
    decay_length_m: float,
    cooling_height_m: float,
    lateral_coefficient: float,
) -> np.ndarray:
    """Lateral guidance force of one container [N] along y_m, restoring towards the rail centre line.

    ``F_y = -dU/d(dy) = -(c_lat / (2 lam)) A_c e^{-(h + h_fc)/(2 lam)} g(dy) dy`` for ``h >= 0``.

    Parameters
    ----------
    gap_m : array_like
        Gap h [m].
    offset_m : array_like
        Lateral offset dy from the rail centre line [m].
    container_force_N : float
        Container coefficient A_c [N].
    decay_length_m : float
        Decay length lam [m].
    cooling_height_m : float
        Field-cooling height h_fc [m].
    lateral_coefficient : float
        Lateral coefficient c_lat [-].
    """
    lam = decay_length_m
    dy = np.asarray(offset_m, dtype=float)
    frozen = container_force_N * math.exp(-cooling_height_m / (2.0 * lam))
    return (
        -lateral_coefficient / (2.0 * lam) * frozen * _decay(gap_m, 2.0 * lam, 0)
        * _guidance(dy, lam, lateral_coefficient) * dy
    )


def static_gap(
    load_N: float, container_force_N: float, decay_length_m: float, cooling_height_m: float
) -> float:
    """Gap [m] at which one container's field-cooled force equals ``load_N`` [N] (closed form).

    With ``u = exp(-h / (2 lam))`` and ``b = exp(-h_fc / (2 lam))`` the law reads ``A_c (u^2 - b u)``, so
    ``u = (b + sqrt(b^2 + 4 load / A_c)) / 2`` and ``h = -2 lam ln u``.

    Parameters
    ----------
    load_N : float
        Load carried by the container [N].
    container_force_N : float
        Container coefficient A_c [N].
    decay_length_m : float
        Decay length lam [m].
    cooling_height_m : float
        Field-cooling height h_fc [m].

    Raises
    ------
    ValueError
        When the load exceeds the container's force at zero gap, ``A_c (1 - b)`` (the cart would touch
        the rail).
    """
    b = math.exp(-cooling_height_m / (2.0 * decay_length_m))
    capacity = container_force_N * (1.0 - b)
    if load_N < 0.0:
        raise ValueError(f"load {load_N:.6g} N per container is negative: expected a load towards the rail")
    if load_N > capacity:
        raise ValueError(
            f"load {load_N:.6g} N per container exceeds its zero-gap force {capacity:.6g} N: "
            "the container would touch the rail"
        )
    u = 0.5 * (b + math.sqrt(b * b + 4.0 * load_N / container_force_N))
    return -2.0 * decay_length_m * math.log(u)
