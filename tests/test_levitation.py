"""Tests of the levitation law: the fit (:mod:`catapult.model.levitation_fit`) and the derivation
(:mod:`derivation.levitation`).

Reference values: ``scipy.optimize.curve_fit`` (an independent least-squares solver) for the fit; exact
symbolic identities and limits for the law; the NumPy mirror against the SymPy expressions.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import ripple_reference
import sympy as sp
from scipy.integrate import quad
from scipy.optimize import brentq, curve_fit
from scipy.special import i0e

import catapult.model.levitation_fit as lf
from catapult.model.parameters import Levitation
from derivation import levitation as lev

# -- the data and the fit ----------------------------------------------------------------------------------


def test_reference_data_is_read_in_metres() -> None:
    gaps, forces = lf.load_reference_data()
    # The CSV (Wang & Wang 2017, Table 6.1): 5 to 30 mm in 5 mm steps, 94.0 N down to 18.1 N.
    np.testing.assert_allclose(gaps, np.arange(1, 7) * 5e-3, rtol=1e-15)
    np.testing.assert_array_equal(forces, [94.0, 68.9, 47.9, 34.4, 25.0, 18.1])


def _curve_fit(gaps: np.ndarray, forces: np.ndarray) -> np.ndarray:
    popt, _ = curve_fit(
        lambda h, a, lam: a * np.exp(-h / lam),
        gaps,
        forces,
        p0=[100.0, 0.01],  # a rough start of its own, not the log-linear one of fit_zfc
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
        maxfev=10000,
    )
    return popt


def test_fit_matches_scipy_curve_fit() -> None:
    gaps, forces = lf.load_reference_data()
    fit = lf.fit_zfc(gaps, forces)
    a_ref, lam_ref = _curve_fit(gaps, forces)
    # Both minimise the same sum of squares; 1e-8 relative is the brief's agreement (curve_fit's own
    # stopping tolerances limit it, not fit_zfc's 1e-14 step criterion).
    assert fit.reference_force_N == pytest.approx(a_ref, rel=1e-8)
    assert fit.decay_length_m == pytest.approx(lam_ref, rel=1e-8)
    assert fit.n_points == 6


def test_fit_covariance_matches_scipy_curve_fit_pcov() -> None:
    # Reference: curve_fit's pcov, s^2 (J^T J)^-1 from its own Jacobian at its own optimum (1e-6: the two
    # optima agree to 1e-8 and the Jacobians are evaluated there).
    gaps, forces = lf.load_reference_data()
    fit = lf.fit_zfc(gaps, forces)
    _, pcov = curve_fit(lambda h, a, lam: a * np.exp(-h / lam), gaps, forces, p0=[100.0, 0.01],
                        xtol=1e-15, ftol=1e-15, gtol=1e-15, maxfev=10000)
    np.testing.assert_allclose(np.array(fit.covariance), pcov, rtol=1e-6)
    sa, sl = fit.standard_errors
    assert fit.correlation == pytest.approx(pcov[0, 1] / math.sqrt(pcov[0, 0] * pcov[1, 1]), rel=1e-6)
    assert sa > 0 and sl > 0 and -1 < fit.correlation < 1


def test_fit_residuals_are_reported_and_small() -> None:
    gaps, forces = lf.load_reference_data()
    fit = lf.reference_fit()
    residual = fit.reference_force_N * np.exp(-gaps / fit.decay_length_m) - forces
    assert fit.rms_residual_N == pytest.approx(math.sqrt(np.mean(residual**2)), rel=1e-12)
    assert fit.max_relative_residual == pytest.approx(np.max(np.abs(residual) / forces), rel=1e-12)
    # Measured: rms 0.6105 N, largest relative residual 1.74 % (at 10 mm); the brief's bound is 3 N rms.
    assert fit.rms_residual_N < 3.0
    assert fit.rms_residual_N == pytest.approx(0.6105128, rel=1e-6)
    assert fit.max_relative_residual < 0.02
    # At the optimum the residual is orthogonal to the Jacobian columns (normal equations).
    e = np.exp(-gaps / fit.decay_length_m)
    jac = np.column_stack([e, fit.reference_force_N * e * gaps / fit.decay_length_m**2])
    # Relative to the sum of the magnitudes of the terms, so only rounding (~1e-16 each) is left.
    np.testing.assert_allclose((jac.T @ residual) / (np.abs(jac).T @ np.abs(residual)), 0.0, atol=1e-12)


def test_reference_fit_is_cached_and_matches_defaults() -> None:
    assert lf.reference_fit() is lf.reference_fit()
    fit = lf.reference_fit()
    defaults = Levitation()
    # The defaults are the fit rounded to 10 significant digits: equal to 1e-8 relative (brief).
    assert defaults.reference_force_N == pytest.approx(fit.reference_force_N, rel=1e-8)
    assert defaults.decay_length_m == pytest.approx(fit.decay_length_m, rel=1e-8)
    assert float(f"{fit.reference_force_N:.10g}") == defaults.reference_force_N
    assert float(f"{fit.decay_length_m:.10g}") == defaults.decay_length_m


@pytest.mark.parametrize(("a", "lam"), [(131.7, 0.015), (50.0, 0.011), (2.5e3, 0.004), (0.3, 0.08)])
def test_exact_exponential_is_recovered(a: float, lam: float) -> None:
    gaps = np.linspace(0.002, 0.04, 9)
    fit = lf.fit_zfc(gaps, a * np.exp(-gaps / lam))
    # Noise-free data: only rounding of the data (1e-16) remains; 1e-10 is the brief's bound.
    assert fit.reference_force_N == pytest.approx(a, rel=1e-10)
    assert fit.decay_length_m == pytest.approx(lam, rel=1e-10)
    assert fit.rms_residual_N < 1e-10 * a


def test_noisy_exponential_needs_the_nonlinear_step() -> None:
    # A log-linear fit weights small forces more; the absolute-residual optimum differs and must match scipy.
    gaps = np.linspace(0.002, 0.04, 12)
    rng = np.random.default_rng(12345)
    forces = 80.0 * np.exp(-gaps / 0.012) * (1.0 + 0.05 * rng.standard_normal(gaps.size))
    fit = lf.fit_zfc(gaps, forces)
    slope, _intercept = np.polyfit(gaps, np.log(forces), 1)
    assert abs(fit.decay_length_m + 1.0 / slope) > 1e-6 * fit.decay_length_m  # not the starting value
    a_ref, lam_ref = _curve_fit(gaps, forces)
    assert fit.reference_force_N == pytest.approx(a_ref, rel=1e-8)
    assert fit.decay_length_m == pytest.approx(lam_ref, rel=1e-8)
    assert fit.iterations > 1


def test_non_convergence_raises_with_iteration_count(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(lf, "MAX_ITERATIONS", 1)
    with pytest.raises(RuntimeError, match="did not converge in 1 iterations"):
        lf.fit_zfc(*lf.load_reference_data())


@pytest.mark.parametrize(
    ("gaps", "forces", "message"),
    [
        ([0.01, 0.02], [1.0], "equal length"),
        ([0.01], [1.0], "at least two distinct gaps"),
        ([0.01, 0.02], [1.0, -1.0], "positive"),
        ([0.01, 0.02], [1.0, 2.0], "do not decrease"),
        ([0.01, np.nan], [2.0, 1.0], "finite"),
    ],
)
def test_fit_rejects_bad_data(gaps: list[float], forces: list[float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        lf.fit_zfc(gaps, forces)


# -- the law (SymPy) -----------------------------------------------------------------------------------------

h, dy, hdot, dydot = sp.symbols("h dy hdot dydot", real=True)
A_c, lam, h_fc, c_lat, c = sp.symbols("A_c lambda h_fc c_lat c", positive=True)
#: A gap above the rail top (h >= 0), where the law is the exponential one and not its continuation.
h_top = sp.Symbol("h", nonnegative=True)


def test_no_force_at_the_cooling_height() -> None:
    assert sp.simplify(lev.vertical_force(h_fc, A_c, lam, h_fc)) == 0


def test_repulsive_below_attractive_above() -> None:
    f = lev.vertical_force(h_top, A_c, lam, h_fc)
    # Exact factorisation: F_z = A_c exp(-(h + h_fc)/(2 lam)) (exp((h_fc - h)/(2 lam)) - 1).
    factored = A_c * sp.exp(-(h_top + h_fc) / (2 * lam)) * (sp.exp((h_fc - h_top) / (2 * lam)) - 1)
    assert sp.simplify(sp.expand(f - factored)) == 0
    values = {A_c: 72.9, lam: 0.015, h_fc: 0.025}
    fz = sp.lambdify(h_top, f.subs(values), "numpy")
    below, above = np.linspace(0.0, 0.0249, 50), np.linspace(0.0251, 0.2, 50)
    assert np.all(fz(below) > 0.0)
    assert np.all(fz(above) < 0.0)


def test_monotone_decreasing_up_to_the_largest_attraction() -> None:
    f = lev.vertical_force(h_top, A_c, lam, h_fc)
    df = sp.diff(f, h_top)
    h_star = h_fc + 2 * lam * sp.log(2)
    assert sp.simplify(df.subs(h_top, h_star)) == 0  # stationary point: largest attraction
    # dF/dh = exp(-(h + h_fc)/(2 lam)) A_c / (2 lam) (1 - 2 exp((h_fc - h)/(2 lam))) < 0 for h < h_star.
    factored = A_c / (2 * lam) * sp.exp(-(h_top + h_fc) / (2 * lam)) * (1 - 2 * sp.exp((h_fc - h_top) / (2 * lam)))
    assert sp.simplify(sp.expand(df - factored)) == 0
    values = {A_c: 72.9, lam: 0.015, h_fc: 0.025}
    grid = np.linspace(0.0, float(h_star.subs(values)), 400)
    fz = sp.lambdify(h_top, f.subs(values), "numpy")(grid)
    assert np.all(np.diff(fz) < 0.0)


def test_zero_field_cooled_limit() -> None:
    f = lev.vertical_force(h_top, A_c, lam, h_fc)
    assert sp.simplify(sp.limit(f, h_fc, sp.oo) - lev.zfc_force(h_top, A_c, lam)) == 0
    assert sp.limit(f, h_top, sp.oo) == 0


def test_lateral_force_is_restoring_and_zero_on_the_centre_line() -> None:
    fy = lev.lateral_force(h_top, dy, A_c, lam, h_fc, c_lat)
    assert fy.subs(dy, 0) == 0
    stiffness = sp.simplify(fy / dy)
    assert stiffness.is_negative  # F_y / dy < 0 for every admissible gap and positive parameters
    # Small-offset stiffness c_lat A_c exp(-(h + h_fc)/(2 lam)) / (2 lam) (module docstring, section 4).
    expected = -c_lat * A_c * sp.exp(-(h_top + h_fc) / (2 * lam)) / (2 * lam)
    assert sp.simplify(stiffness.subs(dy, 0) - expected) == 0
    grid = sp.lambdify((h_top, dy), fy.subs({A_c: 72.9, lam: 0.015, h_fc: 0.025, c_lat: 0.52}), "numpy")
    offsets = np.linspace(-0.02, 0.02, 41)
    values = grid(0.01, offsets)
    assert np.all(np.sign(values) == -np.sign(offsets))


def test_forces_are_the_negative_gradient_of_one_potential() -> None:
    # Exact identity: F = -grad U, so the field is curl-free (dF_z/d(dy) = dF_y/dh, mixed partials of U).
    u = lev.potential(h, dy, A_c, lam, h_fc, c_lat)
    fz = lev.vertical_force(h, A_c, lam, h_fc, dy, c_lat)
    fy = lev.lateral_force(h, dy, A_c, lam, h_fc, c_lat)
    assert sp.simplify(fz + sp.diff(u, h)) == 0
    assert sp.simplify(fy + sp.diff(u, dy)) == 0
    assert sp.simplify(sp.diff(fz, dy) - sp.diff(fy, h)) == 0


def test_work_around_a_closed_loop_vanishes() -> None:
    # Reference: a conservative field does no work around a closed path. The loop (6 mm <= h <= 14 mm,
    # 0 <= dy <= 8 mm) is integrated with scipy.integrate.quad on the NumPy mirror; the forces there are
    # ~10 N, so the loop's work (~1e-3 N m scale per leg) must cancel to 1e-12 J. The former law
    # (F_y ~ dy / (h + h_fc) with no F_z partner) left ~1e-4 J per loop.
    a, ell, hc, cl = 72.9, 0.015, 0.025, 0.52
    h0, h1, y1 = 0.006, 0.014, 0.008

    def fz(g: float, y: float) -> float:
        return float(lf.vertical_force(g, a, ell, hc, y, cl))

    def fy(g: float, y: float) -> float:
        return float(lf.lateral_force(g, y, a, ell, hc, cl))

    legs = [
        quad(lambda g: fz(g, 0.0), h0, h1, epsabs=1e-15, epsrel=1e-13)[0],
        quad(lambda y: fy(h1, y), 0.0, y1, epsabs=1e-15, epsrel=1e-13)[0],
        quad(lambda g: fz(g, y1), h1, h0, epsabs=1e-15, epsrel=1e-13)[0],
        quad(lambda y: fy(h0, y), y1, 0.0, epsabs=1e-15, epsrel=1e-13)[0],
    ]
    assert abs(legs[1]) > 1e-3  # the lateral legs do work of their own
    assert abs(sum(legs)) < 1e-12
    # And the work along any path is the drop in U (here the straight leg at dy = y1).
    drop = float(lf.potential(h1, y1, a, ell, hc, cl) - lf.potential(h0, y1, a, ell, hc, cl))
    assert legs[2] == pytest.approx(drop, rel=1e-10)


def test_continuation_below_the_rail_top_is_finite_stiff_and_smooth() -> None:
    # Module docstring, section 5: below h = 0 the potential is its own second-order Taylor polynomial, so
    # U, F_z and dF_z/dh are continuous at the rail top, the force grows linearly with the penetration at
    # the zero-gap stiffness (hand value: A_c (1/lam - exp(-h_fc/(2 lam))/(2 lam))), and nothing is singular
    # (the former law diverged at h = -h_fc).
    a, ell, hc, cl = 72.9, 0.015, 0.025, 0.52
    k0 = a * (1.0 / ell - math.exp(-hc / (2 * ell)) / (2 * ell))
    assert float(lf.vertical_stiffness(0.0, a, ell, hc)) == pytest.approx(k0, rel=1e-14)
    f0 = float(lf.vertical_force(0.0, a, ell, hc))
    assert f0 == pytest.approx(a * (1.0 - math.exp(-hc / (2 * ell))), rel=1e-14)
    for depth in (1e-6, 0.01, hc, 0.1, 1.0, 100.0):
        assert float(lf.vertical_force(-depth, a, ell, hc)) == pytest.approx(f0 + k0 * depth, rel=1e-12)
        for y in (0.0, 0.01, -0.05):
            values = [lf.potential(-depth, y, a, ell, hc, cl), lf.lateral_force(-depth, y, a, ell, hc, cl),
                      lf.vertical_force(-depth, a, ell, hc, y, cl)]
            assert np.all(np.isfinite(values))
    # Continuity at the rail top: the difference across h = 0 shrinks with the step (a jump would not):
    # 100 times smaller steps give a difference at most 2 % of the larger one.
    for fun in (lambda g: lf.potential(g, 0.004, a, ell, hc, cl),
                lambda g: lf.vertical_force(g, a, ell, hc, 0.004, cl),
                lambda g: lf.vertical_stiffness(g, a, ell, hc, 0.004, cl)):
        wide, narrow = (abs(float(fun(e)) - float(fun(-e))) for e in (1e-6, 1e-8))
        assert narrow <= 0.02 * wide + 1e-12
    # And the SymPy law takes the same branch values as the mirror below the rail top.
    fz = sp.lambdify((h, dy), lev.vertical_force(h, a, ell, hc, dy, cl), "numpy")
    assert fz(-0.05, 0.003) == pytest.approx(float(lf.vertical_force(-0.05, a, ell, hc, 0.003, cl)), rel=1e-13)


def test_lateral_offset_weakens_the_attraction() -> None:
    # Module docstring, section 4: off the centre line the frozen image attracts less, so F_z rises by
    # 2 lam A_c exp(-(h + h_fc)/(2 lam)) (1 - g(dy)) / (2 lam) (hand form of -dU/dh).
    a, ell, hc, cl = 72.9, 0.015, 0.025, 0.52
    for g_, y in ((0.01, 0.005), (0.02, 0.03)):
        rise = a * math.exp(-(g_ + hc) / (2 * ell)) * (1.0 - math.exp(-cl * y * y / (8 * ell * ell)))
        off = float(lf.vertical_force(g_, a, ell, hc, y, cl)) - float(lf.vertical_force(g_, a, ell, hc))
        assert off == pytest.approx(rise, rel=1e-9)


def test_damping_opposes_the_rate() -> None:
    assert lev.damping_force(hdot, c) == -c * hdot
    assert lev.damping_force(sp.Float(0.1), 5).is_negative


def _numeric_params(**overrides: float) -> dict[str, float]:
    return dataclasses.asdict(dataclasses.replace(Levitation(), **overrides))


@pytest.mark.slow  # 1.5-3 s: the Jacobian of the full law (ripple and fade included) in every parameter
def test_wrench_in_frame_m_signs_and_smoothness() -> None:
    syms = lev.levitation_symbols()
    w = lev.levitation_wrench_m(h, hdot, dy, dydot, syms)
    assert w.shape == (3, 1)
    # A uniform rail (no ripple, no joints) with a constant damping (fade exponent 0) is the law of sections
    # 1 to 6 that the symbolic identities below check; the ripple and the fade have tests of their own.
    uniform = {syms["ripple_amplitude"]: 0, syms["joint_depth"]: 0, syms["damping_fade_exponent"]: 0}
    assert w[0].subs(uniform) == 0
    jac = w.jacobian([h, hdot, dy, dydot, *syms.values()])
    assert not jac.has(sp.Derivative)
    # The only branch is the continuation below the rail top: the force and its Jacobian are continuous
    # across h = 0 (one-sided values 1e-13 m apart agree to rounding).
    numeric = {syms[k]: v for k, v in _numeric_params().items()}
    for expr in (w, jac[:, 0]):
        f = sp.lambdify((h, dy, hdot, dydot), expr.subs(numeric), "numpy")
        above, below = np.array(f(1e-13, 0.004, 0.0, 0.0), float), np.array(f(-1e-13, 0.004, 0.0, 0.0), float)
        np.testing.assert_allclose(above, below, rtol=1e-9, atol=1e-9)
    a_c = lev.container_force(syms)
    c_lat_sym = syms["lateral_coefficient"]
    fz = lev.vertical_force(h, a_c, syms["decay_length_m"], syms["field_cooling_height_m"], dy, c_lat_sym)
    fy = lev.lateral_force(
        h, dy, a_c, syms["decay_length_m"], syms["field_cooling_height_m"], syms["lateral_coefficient"]
    )
    flat = w.subs(uniform)
    assert sp.simplify(flat[2] + fz - syms["vertical_damping_Nspm"] * hdot) == 0  # z_m down: -(F_z - c_z hdot)
    assert sp.simplify(flat[1] - fy + syms["lateral_damping_Nspm"] * dydot) == 0
    # Numerically: below the cooling height the force on the container points up (-z_m), and a gap
    # opening (hdot > 0) reduces it.
    params = _numeric_params(damping_fade_exponent=0.0)
    at_rest = lev.levitation_wrench_m(0.01, 0.0, 0.0, 0.0, params)
    opening = lev.levitation_wrench_m(0.01, 0.1, 0.0, 0.0, params)
    assert float(at_rest[2]) < 0.0
    assert float(opening[2]) > float(at_rest[2])
    assert float(opening[2] - at_rest[2]) == pytest.approx(0.1 * params["vertical_damping_Nspm"], rel=1e-12)


def test_wrench_accepts_a_levitation_instance_and_names_missing_keys() -> None:
    params = Levitation()
    by_obj = lev.levitation_wrench_m(0.012, 0.0, 0.003, 0.0, params)
    by_map = lev.levitation_wrench_m(0.012, 0.0, 0.003, 0.0, dataclasses.asdict(params))
    assert sp.simplify(by_obj - by_map) == sp.zeros(3, 1)
    with pytest.raises(KeyError, match="field_cooling_height_m"):
        lev.levitation_wrench_m(h, hdot, dy, dydot, {k: 1 for k in lev.LEVITATION_PARAMETERS[:8]})


def test_container_scale_formula() -> None:
    n, d, t, d_ref, t_ref, f_b = sp.symbols("n d t d_ref t_ref f_B", positive=True)
    assert lev.container_force_scale(n, d, t, d_ref, t_ref, f_b) == n * d**2 * t * f_b / (d_ref**2 * t_ref)
    defaults = Levitation()
    numeric = lf.container_force_scale(
        defaults.discs_per_container,
        defaults.disc_diameter_m,
        defaults.disc_thickness_m,
        defaults.reference_disc_diameter_m,
        defaults.reference_disc_thickness_m,
        defaults.field_factor,
    )
    # 4 (21/30)^2 (8/17) 0.6 by hand.
    assert numeric == pytest.approx(4 * 0.49 * 8 / 17 * 0.6, rel=1e-14)


# -- NumPy mirror ----------------------------------------------------------------------------------------------


def test_numpy_mirror_matches_sympy() -> None:
    args = (h, dy, A_c, lam, h_fc, c_lat)
    u = sp.lambdify(args, lev.potential(*args), "numpy")
    fz = sp.lambdify(args, lev.vertical_force(h, A_c, lam, h_fc, dy, c_lat), "numpy")
    fy = sp.lambdify(args, lev.lateral_force(*args), "numpy")
    kz = sp.lambdify(args, -sp.diff(lev.vertical_force(h, A_c, lam, h_fc, dy, c_lat), h), "numpy")
    rng = np.random.default_rng(7)
    for _ in range(80):
        gap, off = rng.uniform(-0.03, 0.05), rng.uniform(-0.04, 0.04)
        a, ell, hc, cl = rng.uniform(10, 200), rng.uniform(0.005, 0.03), rng.uniform(0.005, 0.05), rng.uniform(0, 2)
        point = (gap, off, a, ell, hc, cl)
        assert lf.potential(*point) == pytest.approx(u(*point), rel=1e-12, abs=1e-12)
        assert lf.vertical_force(gap, a, ell, hc, off, cl) == pytest.approx(fz(*point), rel=1e-12, abs=1e-12)
        assert lf.lateral_force(*point) == pytest.approx(fy(*point), rel=1e-12, abs=1e-12)
        assert lf.vertical_stiffness(gap, a, ell, hc, off, cl) == pytest.approx(kz(*point), rel=1e-12, abs=1e-9)


def test_static_gap_closed_form_matches_brentq() -> None:
    a_c, ell, hc = 72.9, 0.015, 0.025
    for load in (1.0, 14.7, 30.0):
        gap = lf.static_gap(load, a_c, ell, hc)
        ref = brentq(lambda g, load=load: lf.vertical_force(g, a_c, ell, hc) - load, 0.0, hc, xtol=1e-15)
        assert gap == pytest.approx(ref, rel=1e-10)
    assert lf.static_gap(0.0, a_c, ell, hc) == pytest.approx(hc, rel=1e-14)
    with pytest.raises(ValueError, match="touch the rail"):
        lf.static_gap(1e3, a_c, ell, hc)
    with pytest.raises(ValueError, match="negative"):
        lf.static_gap(-1.0, a_c, ell, hc)


# -- the rails' ripple (section 7) ---------------------------------------------------------------------------

x_m = sp.Symbol("x_m", real=True)
#: A rippled rail for the numeric checks: strong ripple and joints so that every term carries weight.
_RIPPLE = lev.RailRipple(0.2, 0.05, 0.3, 0.5, 0.005)
_LAW = {"A_c": 72.9, "lam": 0.015, "h_fc": 0.025, "c_lat": 0.52}


def _ripple_by_hand(x: float, g: float, r: lev.RailRipple = _RIPPLE, ell: float = _LAW["lam"]) -> float:
    return ripple_reference.ripple(x, g, r.amplitude, r.pitch, r.joint_depth, r.joint_spacing, r.joint_width, ell)


def _rippled_potential_by_hand(x: float, g: float, y: float) -> float:
    """U of section 7 from the NumPy mirror's two images (catapult.model.levitation_fit), h >= 0."""
    a, ell, hc, cl = _LAW.values()
    diamagnetic = a * ell * math.exp(-g / ell)
    frozen = float(lf.potential(g, y, a, ell, hc, cl)) - diamagnetic
    return ripple_reference.rippled_potential(_ripple_by_hand(x, g), diamagnetic, frozen)


def _lambdified(expr: sp.Expr) -> object:
    return sp.lambdify((x_m, h, dy), expr, "math")


@pytest.fixture(scope="module")
def laws() -> dict[str, object]:
    """U, F_x, F_z, F_y and the stiffness K_z = -dF_z/dh of the law under test over _RIPPLE (numeric law)."""
    values = _LAW.values()
    forces = {"U": lev.potential(h, dy, *values, x_m, _RIPPLE),
              "F_x": lev.longitudinal_force(x_m, h, dy, *values, _RIPPLE),
              "F_z": lev.vertical_force(h, *list(values)[:3], dy, _LAW["c_lat"], x_m, _RIPPLE),
              "F_y": lev.lateral_force(h, dy, *values, x_m, _RIPPLE)}
    forces["K_z"] = -sp.diff(forces["F_z"], h)
    return {k: _lambdified(v) for k, v in forces.items()}


def test_ripple_matches_the_formula_of_the_docstring(laws: dict) -> None:
    # Reference: eps(x, h) and the rippled potential written out by hand from section 7 (math, not SymPy), on
    # the exponential branch (h >= 0) and at points near and far from joints and block boundaries. 1e-12.
    eps = sp.lambdify((x_m, h), lev.field_ripple(x_m, h, _LAW["lam"], _RIPPLE), "math")
    for x in (0.0, 0.004, 0.0125, 0.25, 0.4987, 1.013):
        for g in (0.0, 0.003, 0.01, 0.02):
            assert eps(x, g) == pytest.approx(_ripple_by_hand(x, g), rel=1e-12, abs=1e-15)
            assert laws["U"](x, g, 0.004) == pytest.approx(_rippled_potential_by_hand(x, g, 0.004), rel=1e-12)
    # At the rail top a joint's dip is the periodic Gaussian -d_j exp(-x^2 / (2 w_j^2)) near x = 0 and the
    # pitch's dip is -a_p at every block boundary: eps(0, 0) = -(a_p + d_j) exactly.
    assert eps(0.0, 0.0) == pytest.approx(-(_RIPPLE.amplitude + _RIPPLE.joint_depth), rel=1e-15)
    near = 0.003  # 0.6 w_j from the joint, mid-way between cos(k_p x) = 1 and 0
    gaussian = -_RIPPLE.joint_depth * math.exp(-near**2 / (2 * _RIPPLE.joint_width**2))
    pitch_part = -_RIPPLE.amplitude * math.cos(2 * math.pi * near / _RIPPLE.pitch)
    # The periodic Gaussian differs from the Gaussian by (2 pi x / L)^4 / 24 / sigma^2 terms: ~1e-5 here.
    assert eps(near, 0.0) == pytest.approx(gaussian + pitch_part, abs=1e-4)


def test_rippled_forces_are_the_negative_gradient_of_the_potential(laws: dict) -> None:
    # Reference: central finite differences of U (an independent numeric derivative, step 1e-7 m, error
    # ~ U''' s^2 ~ 1e-8 of the force) at points over a rippled rail; F_x = -dU/dx_m, F_z = -dU/dh,
    # F_y = -dU/d(dy).
    s = 1e-7
    for x, g, y in ((0.011, 0.01, 0.003), (0.2493, 0.008, -0.002), (0.5012, 0.015, 0.0)):
        u = laws["U"]
        fx = -(u(x + s, g, y) - u(x - s, g, y)) / (2 * s)
        fz = -(u(x, g + s, y) - u(x, g - s, y)) / (2 * s)
        fy = -(u(x, g, y + s) - u(x, g, y - s)) / (2 * s)
        scale = abs(laws["F_z"](x, g, y))
        assert laws["F_x"](x, g, y) == pytest.approx(fx, abs=1e-6 * scale)
        assert laws["F_z"](x, g, y) == pytest.approx(fz, abs=1e-6 * scale)
        assert laws["F_y"](x, g, y) == pytest.approx(fy, abs=1e-6 * scale)


def test_work_around_a_closed_path_in_x_and_gap_vanishes(laws: dict) -> None:
    # Reference: a conservative field does no work around a closed path. The loop x_m in [0.49, 0.52] m
    # (across a joint and a block boundary), h in [6, 14] mm at dy = 3 mm is integrated with
    # scipy.integrate.quad; each leg does work of order 1e-3 to 1e-2 J, the sum cancels to 1e-12 J.
    x0, x1, h0, h1, y = 0.49, 0.52, 0.006, 0.014, 0.003
    opts = {"epsabs": 1e-15, "epsrel": 1e-13, "limit": 200}
    legs = [
        quad(lambda x: laws["F_x"](x, h0, y), x0, x1, **opts)[0],
        quad(lambda g: laws["F_z"](x1, g, y), h0, h1, **opts)[0],
        quad(lambda x: laws["F_x"](x, h1, y), x1, x0, **opts)[0],
        quad(lambda g: laws["F_z"](x0, g, y), h1, h0, **opts)[0],
    ]
    assert min(abs(w) for w in legs) > 1e-5  # every leg does work of its own
    assert abs(legs[0] + legs[2]) > 1e-5  # the along-rail legs do not cancel each other: F_x depends on h
    assert abs(sum(legs)) < 1e-12
    # And the work along a leg is the drop in U.
    assert legs[0] == pytest.approx(laws["U"](x0, h0, y) - laws["U"](x1, h0, y), rel=1e-10)


def test_zero_ripple_is_the_uniform_rail_exactly() -> None:
    # Exact identity: with a_p = d_j = 0 the potential (and so every force) is the uniform rail's, and the
    # along-rail force vanishes, for any pitch, spacing and width (symbols).
    pitch, spacing, width = sp.symbols("p_m L_j w_j", positive=True)
    flat = lev.RailRipple(0, pitch, 0, spacing, width)
    args = (A_c, lam, h_fc, c_lat)
    assert sp.simplify(lev.potential(h, dy, *args, x_m, flat) - lev.potential(h, dy, *args)) == 0
    assert sp.simplify(lev.longitudinal_force(x_m, h, dy, *args, flat)) == 0
    assert lev.longitudinal_force(x_m, h, dy, *args, None) == 0


def test_ripple_decays_with_the_gap_as_laplace_says() -> None:
    # Reference: a field varying as cos(k_p x) with transverse decay k_0 solves Laplace's equation only if it
    # decays as exp(-sqrt(k_p^2 + k_0^2) h) (the separation constant); relative to the mean field, exp(-kappa h)
    # with kappa = sqrt(k_p^2 + k_0^2) - k_0. The pitch term of eps at two gaps: ratio exp(-kappa dh). 1e-12.
    pitch_only = lev.RailRipple(0.1, 0.05, 0, 0.5, 0.005)
    eps = sp.lambdify(h, lev.field_ripple(0.0, h, 0.015, pitch_only), "math")
    k0, kp = 1 / 0.03, 2 * math.pi / 0.05
    assert eps(0.012) / eps(0.002) == pytest.approx(math.exp(-(math.hypot(kp, k0) - k0) * 0.01), rel=1e-12)
    # The joint's dip keeps its area (the flux deficit under the half-plane's Poisson kernel) as it widens,
    # up to the periodic Gaussian's own correction. Reference: the integral over one spacing by quad against
    # the closed form of the periodic Gaussian exp((cos t - 1) / s^2), L exp(-1/s^2) I_0(1/s^2)
    # (scipy.special.i0e), 1e-10; and the area at 10 mm within 0.3 % of the rail top's (the correction
    # (2 pi h / L)^2 / 8 = 0.2 %).
    joint_only = lev.RailRipple(0, 0.05, 0.3, 0.5, 0.005)
    dip = sp.lambdify((x_m, h), lev.field_ripple(x_m, h, 0.015, joint_only), "math")
    areas = []
    for g in (0.0, 0.01):
        spread = math.hypot(0.005, g)
        closed = -0.3 * 0.005 / spread * 0.5 * i0e((0.5 / (2 * math.pi * spread)) ** 2)
        area = quad(lambda x, g=g: dip(x, g), -0.25, 0.25, epsabs=1e-14, limit=200)[0]
        assert area == pytest.approx(closed, rel=1e-10)
        areas.append(area)
    assert areas[1] == pytest.approx(areas[0], rel=3e-3)
    assert areas[0] == pytest.approx(-0.3 * 0.005 * math.sqrt(2 * math.pi), rel=3e-3)  # the Gaussian's area


def test_ripple_below_the_rail_top_is_finite_and_smooth(laws: dict) -> None:
    # Section 7: the pitch term continues quadratically below the rail top (continued_decay), the joint's
    # width sqrt(w_j^2 + h^2) is even in h: the potential, forces and stiffness are continuous at h = 0
    # (one-sided values 1e-13 m apart agree to 1e-8: slopes up to ~1e4 per metre) and finite deep inside.
    for x in (0.0, 0.013):
        for fun in laws.values():
            assert fun(x, 1e-13, 0.002) == pytest.approx(fun(x, -1e-13, 0.002), rel=1e-8, abs=1e-8)
            assert math.isfinite(fun(x, -0.5, 0.002))


# -- damping that fades with the gap (section 6) -------------------------------------------------------------

c_ref, h_ref, fade = sp.symbols("c_ref h_ref n", positive=True)


def test_faded_damping_is_the_constant_one_at_the_reference_gap() -> None:
    # Exact identities: c(h_ref) = c_ref for every fade exponent and decay length, and n = 0 is constant.
    assert sp.simplify(lev.damping_coefficient(h_ref, c_ref, h_ref, fade, lam) - c_ref) == 0
    assert sp.simplify(lev.damping_coefficient(h, c_ref, h_ref, 0, lam) - c_ref) == 0
    # Above the rail top it is c_ref exp(-n (h - h_ref) / lam) (section 6), exactly.
    expected = c_ref * sp.exp(-fade * (h_top - h_ref) / lam)
    assert sp.simplify(lev.damping_coefficient(h_top, c_ref, h_ref, fade, lam) - expected) == 0


def test_faded_damping_is_positive_and_continuous_for_every_gap() -> None:
    # The Taylor continuation below the rail top, 1 - r h + (r h)^2 / 2, has no real root (discriminant
    # -1 < 0), so c(h) > 0 for every gap; value and slope are continuous at h = 0.
    cz = sp.lambdify(h, lev.damping_coefficient(h, 10.0, 0.01, 1.0, 0.015), "math")
    dcz = sp.lambdify(h, sp.diff(lev.damping_coefficient(h, 10.0, 0.01, 1.0, 0.015), h), "math")
    for g in np.linspace(-2.0, 0.1, 211):
        assert cz(g) > 0.0
    assert cz(1e-13) == pytest.approx(cz(-1e-13), rel=1e-10)
    assert dcz(1e-13) == pytest.approx(dcz(-1e-13), rel=1e-10)
    assert cz(0.01) == pytest.approx(10.0, rel=1e-15)
    assert cz(0.025) == pytest.approx(10.0 * math.exp(-1.0), rel=1e-13)  # one decay length up: 1/e


def test_dissipation_function_is_positive_semidefinite_and_gives_the_dampers() -> None:
    # Rayleigh: D is a quadratic form in the rates with Hessian diag(c_z(h), c_y(h)) >= 0, and the dampers
    # of levitation_wrench_m are -dD/d(rate): exact identities on the symbolic law.
    syms = lev.levitation_symbols()
    d = lev.dissipation_function(h, hdot, dydot, syms)
    hessian = sp.hessian(d, (hdot, dydot))
    args = (syms["damping_reference_gap_m"], syms["damping_fade_exponent"], syms["decay_length_m"])
    c_z = lev.damping_coefficient(h, syms["vertical_damping_Nspm"], *args)
    c_y = lev.damping_coefficient(h, syms["lateral_damping_Nspm"], *args)
    assert sp.simplify(hessian - sp.diag(c_z, c_y)) == sp.zeros(2, 2)
    assert sp.simplify(d - (c_z * hdot**2 + c_y * dydot**2) / 2) == 0
    # Numerically on a grid of gaps (both branches) and rates: D >= 0 and the power 2 D of the dampers.
    values = {syms[k]: v for k, v in _numeric_params().items()}
    power = sp.lambdify((h, hdot, dydot), (d).subs(values), "math")
    rng = np.random.default_rng(3)
    for g, r1, r2 in zip(rng.uniform(-0.05, 0.05, 50), rng.normal(0, 0.2, 50), rng.normal(0, 0.2, 50), strict=True):
        assert power(g, r1, r2) >= 0.0


@pytest.mark.slow  # 1-2 s: simplifying the full symbolic wrench
def test_dampers_of_the_wrench_are_the_rayleigh_forces() -> None:
    # Exact identity: the rate-dependent part of levitation_wrench_m is -dD/d(rate) = -c(h) rate.
    syms = lev.levitation_symbols()
    args = (syms["damping_reference_gap_m"], syms["damping_fade_exponent"], syms["decay_length_m"])
    c_z = lev.damping_coefficient(h, syms["vertical_damping_Nspm"], *args)
    c_y = lev.damping_coefficient(h, syms["lateral_damping_Nspm"], *args)
    w = lev.levitation_wrench_m(h, hdot, dy, dydot, syms, x_m)
    still = w.subs({hdot: 0, dydot: 0})
    assert sp.simplify(w[2] - still[2] - c_z * hdot) == 0  # z_m down: -(F_z - c_z hdot)
    assert sp.simplify(w[1] - still[1] + c_y * dydot) == 0
