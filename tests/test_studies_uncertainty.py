"""The [uncertainty] table, the distributions, the sampling designs and the Wilson interval.

References: the distributions against scipy's own truncated normal and log-normal moments; the designs
against their defining properties (one stratum per sample for Latin hypercube, per-index streams for
random); the Wilson interval against the roots of its defining quadratic and against scipy's; the interval of a
Saltelli design by its coverage over simulated designs and against a block bootstrap; the round-off rule and
the Sobol' flags on outputs whose indices are known exactly.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy import stats

from catapult.model.parameters import CatapultConfig
from catapult.studies import (
    Distribution,
    Sampling,
    UncertaintyError,
    load_study,
    unit_design,
    wilson_interval,
)
from catapult.studies.statistics import block_wilson_interval, is_round_off, summarize
from catapult.studies.uncertainty import parse_requirements, parse_uncertainty

NOMINAL = CatapultConfig()


def _one(spec: dict, field: str = "cart.mass_kg"):
    return parse_uncertainty({field: spec}, NOMINAL)[0]


@pytest.mark.parametrize(("field", "spec", "named", "says"), [
    ("cart.mas_kg", {"distribution": "normal", "sd": 0.1}, "cart.mas_kg", "did you mean 'cart.mass_kg'"),
    ("wheels.count", {"distribution": "normal", "sd": 0.1}, "wheels.count", "unknown field"),
    ("launch.release", {"distribution": "normal", "sd": 0.1}, "launch.release", "a choice"),
    ("levitation.discs_per_container", {"distribution": "normal", "sd": 1.0}, "levitation.discs_per_container",
     "an integer"),
    ("cart.mass_kg", {"distribution": "gamma", "sd": 0.1}, "cart.mass_kg", "distribution"),
    ("cart.mass_kg", {"sd": 0.1}, "cart.mass_kg", "missing 'distribution'"),
    ("cart.mass_kg", {"distribution": "normal", "sd": -0.1}, "cart.mass_kg", "spread > 0"),
    ("cart.mass_kg", {"distribution": "normal", "sd": 0.0}, "cart.mass_kg", "spread > 0"),
    ("cart.mass_kg", {"distribution": "normal", "sd": 0.1, "relative_sd": 0.1}, "cart.mass_kg", "exactly one"),
    ("cart.mass_kg", {"distribution": "normal"}, "cart.mass_kg", "exactly one"),
    ("cart.mass_kg", {"distribution": "uniform", "sd": 0.1}, "cart.mass_kg", "does not apply"),
    ("cart.mass_kg", {"distribution": "normal", "sd": "big"}, "cart.mass_kg", "finite number"),
    ("cart.mass_kg", {"distribution": "normal", "sd": 0.1, "width": 2}, "cart.mass_kg", "unknown key 'width'"),
    ("cart.mass_kg", {"distribution": "normal", "sd": 0.1, "lower": 4.5}, "cart.mass_kg", "exclude the nominal"),
    ("cart.mass_kg", {"distribution": "normal", "sd": 0.1, "upper": 3.0}, "cart.mass_kg", "exclude the nominal"),
    ("cart.mass_kg", {"distribution": "normal", "sd": 0.1, "lower": 5, "upper": 3}, "cart.mass_kg", "not below"),
    ("cart.mass_kg", {"distribution": "truncated_normal", "sd": 0.1}, "cart.mass_kg", "needs 'lower' or 'upper'"),
    ("cart.motor_x_m", {"distribution": "normal", "relative_sd": 0.1}, "cart.motor_x_m", "nominal value of 0"),
    ("cart.motor_x_m", {"distribution": "lognormal", "sd": 0.01}, "cart.motor_x_m", "nominal value > 0"),
    ("cart.mass_kg", 0.1, "cart.mass_kg", "inline table"),
])
def test_bad_entries_are_refused_naming_the_field(field, spec, named, says):
    with pytest.raises(UncertaintyError) as info:
        parse_uncertainty({field: spec}, NOMINAL)
    assert info.value.field == named
    assert named in str(info.value) and says in str(info.value)


def test_bad_requirements_and_empty_tables_are_refused():
    with pytest.raises(UncertaintyError, match="unknown key 'min_speed'") as info:
        parse_requirements({"min_speed": 3.0})
    assert info.value.field == "requirements.min_speed"
    with pytest.raises(UncertaintyError, match="non-empty"):
        parse_uncertainty({}, NOMINAL)


def test_study_file_splits_uncertainty_requirements_and_configuration(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text('[uncertainty]\n"cart.mass_kg" = { distribution = "uniform", relative_half_width = 0.05 }\n'
                    "[requirements]\nmin_gap_m = 0.002\n[cart]\nmass_kg = 5.0\n")
    study = load_study(path)
    assert study.config.cart.mass_kg == 5.0
    (entry,) = study.uncertain
    assert entry.nominal == 5.0 and entry.spread == pytest.approx(0.25, rel=1e-15)
    assert study.requirements.min_gap_m == 0.002
    bad = tmp_path / "bad.toml"
    bad.write_text('[uncertainty]\n"cart.mass_kg" = { distribution = "normal", sd = -1 }\n')
    with pytest.raises(UncertaintyError, match=str(bad)):
        load_study(bad)


def test_truncated_normal_matches_scipy_truncnorm():
    # Reference: scipy.stats.truncnorm, an independent implementation of the truncated normal (1e-12).
    entry = _one({"distribution": "truncated_normal", "sd": 0.3, "lower": 3.8, "upper": 4.5})
    u = np.linspace(0.001, 0.999, 57)
    a, b = (3.8 - 4.0) / 0.3, (4.5 - 4.0) / 0.3
    np.testing.assert_allclose(entry.ppf(u), stats.truncnorm(a, b, loc=4.0, scale=0.3).ppf(u), rtol=1e-12)


def test_normal_is_cut_to_the_schema_range():
    # cart.mass_kg > 0 in the schema: a normal of sd 4 kg about 4 kg must never give a non-positive mass.
    entry = _one({"distribution": "normal", "sd": 4.0})
    assert entry.lower == 0.0 and entry.upper == 1000.0
    assert np.all(entry.ppf(np.linspace(1e-9, 1 - 1e-9, 101)) > 0)


def test_lognormal_has_the_requested_mean_and_sd():
    # Mean and standard deviation of X from the log-normal moment formulas, computed by scipy's quadrature.
    entry = _one({"distribution": "lognormal", "relative_sd": 0.2})
    dist = entry._frozen()
    assert dist.mean() == pytest.approx(4.0, rel=1e-12)
    assert dist.std() == pytest.approx(0.8, rel=1e-12)
    assert entry.distribution is Distribution.LOGNORMAL


def test_uniform_spans_the_half_width():
    entry = _one({"distribution": "uniform", "half_width": 0.5})
    np.testing.assert_allclose(entry.ppf(np.array([0.0, 0.25, 0.5, 1.0])), [3.5, 3.75, 4.0, 4.5], rtol=1e-15)


def test_random_design_rows_do_not_depend_on_the_study_size():
    # Each sample has its own stream (SeedSequence(seed, spawn_key=(i,))): the first 10 rows of a 25-sample
    # design are the 10-sample design, and equal the i-th child of SeedSequence(seed).spawn.
    small, big = unit_design(10, 3, 42), unit_design(25, 3, 42)
    np.testing.assert_array_equal(small, big[:10])
    child = np.random.SeedSequence(42).spawn(8)[7]
    np.testing.assert_array_equal(big[7], np.random.default_rng(child).random(3))
    assert not np.array_equal(unit_design(10, 3, 43), small)


def test_latin_hypercube_hits_every_stratum_once():
    n = 37
    design = unit_design(n, 4, 5, Sampling.LHS)
    for column in design.T:
        assert sorted(np.floor(column * n).astype(int)) == list(range(n))
    np.testing.assert_array_equal(design, unit_design(n, 4, 5, "lhs"))


def test_sobol_design_is_balanced_at_a_power_of_two():
    # A scrambled Sobol' net of 2^m points has exactly 2^(m-1) points in each half of every axis.
    design = unit_design(64, 3, 9, Sampling.SOBOL)
    assert np.all((design < 0.5).sum(axis=0) == 32)
    np.testing.assert_array_equal(unit_design(40, 3, 9, "sobol"), design[:40])


def _wilson_by_roots(k: int, n: int, z: float) -> tuple[float, float]:
    # The Wilson interval is the set of p with (k/n - p)^2 <= z^2 p (1 - p) / n: the roots of
    # (1 + z^2/n) p^2 - (2 k/n + z^2/n) p + (k/n)^2 = 0.
    phat = k / n
    roots = np.roots([1 + z * z / n, -(2 * phat + z * z / n), phat * phat])
    return float(min(roots.real)), float(max(roots.real))


@pytest.mark.parametrize(("k", "n"), [(0, 10), (1, 10), (5, 10), (10, 10), (3, 1000), (250, 400)])
def test_wilson_interval_matches_its_quadratic(k, n):
    z = stats.norm.ppf(0.975)
    lo, hi = wilson_interval(k, n)
    ref = _wilson_by_roots(k, n, z)
    assert lo == pytest.approx(ref[0], abs=1e-12) and hi == pytest.approx(ref[1], abs=1e-12)
    assert 0.0 <= lo <= k / n <= hi <= 1.0
    # The roots of the quadratic at k = 0 and k = n are exactly 0 and 1 (its constant term, resp. the sum
    # of its coefficients, vanishes): no rounding residue in a reported interval.
    assert (lo == 0.0) == (k == 0) and (hi == 1.0) == (k == n)
    with pytest.raises(ValueError, match="k = 11, n = 10"):
        wilson_interval(11, 10)
    assert math.isclose(z, 1.959963984540054, rel_tol=1e-15)


@pytest.mark.parametrize(("k", "n"), [(0, 12), (1, 12), (7, 40), (40, 40), (96, 384)])
def test_block_interval_of_independent_rows_is_scipys_wilson_interval(k, n):
    # Blocks of one row are independent samples: the interval must be the plain Wilson score interval,
    # computed here by scipy (binomtest's proportion_ci, method "wilson", no continuity correction).
    failed = np.zeros(n)
    failed[:k] = 1.0
    (lo, hi), n_eff = block_wilson_interval(failed, 1)
    ref = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert n_eff == n
    assert lo == pytest.approx(ref.low, abs=1e-12) and hi == pytest.approx(ref.high, abs=1e-12)


def _saltelli_like(rng, blocks, d):
    """Saltelli's rows from independent uniform base matrices A and B: per base point j the block
    A_j, AB_1j, ..., AB_dj, B_j (AB_i is A with column i from B), as SALib orders them."""
    a, b = rng.random((blocks, d)), rng.random((blocks, d))
    rows = [a]
    for i in range(d):
        ab = a.copy()
        ab[:, i] = b[:, i]
        rows.append(ab)
    rows.append(b)
    return np.stack(rows, axis=1).reshape(blocks * (d + 2), d)


def _failed_in(x):
    # P(x0 + x1 > 1.2) for independent uniforms = (2 - 1.2)^2 / 2 = 0.32 (the triangle above the line).
    return (x[:, 0] + x[:, 1] > 1.2).astype(float)


def test_interval_of_a_saltelli_design_covers_the_probability_95_percent_of_the_time():
    # 1000 simulated designs of 48 blocks of 5 rows (d = 3) with the known p = 0.32: the design's interval
    # covers p in 95 % +- 2 % of them (binomial sd of the coverage 0.007, so about 3 sd); the rows taken as
    # independent cover it far less often (about 82 %: the interval is 1.5 times too narrow).
    rng = np.random.default_rng(2)
    p, d, reps = 0.32, 3, 1000
    covered = naive = 0
    for _ in range(reps):
        failed = _failed_in(_saltelli_like(rng, 48, d))
        (lo, hi), _ = block_wilson_interval(failed, d + 2)
        covered += lo <= p <= hi
        lo, hi = wilson_interval(int(failed.sum()), failed.size)
        naive += lo <= p <= hi
    assert 0.93 <= covered / reps <= 0.97
    assert naive / reps < 0.9


def test_interval_of_a_saltelli_design_agrees_with_a_block_bootstrap():
    # Reference: the percentile interval of 5000 bootstrap resamples of the 48 blocks (fixed seed). Both
    # estimate the spread of the mean of 48 block proportions; they may differ by the skew a percentile
    # interval keeps, well below 1/48 = 0.021 (one block's worth), the tolerance.
    d = 3
    failed = _failed_in(_saltelli_like(np.random.default_rng(7), 48, d))
    blocks = failed.reshape(48, d + 2).mean(axis=1)
    boot = np.random.default_rng(0).choice(blocks, size=(5000, blocks.size)).mean(axis=1)
    ref = np.quantile(boot, [0.025, 0.975])
    (lo, hi), n_eff = block_wilson_interval(failed, d + 2)
    assert lo == pytest.approx(ref[0], abs=1.0 / 48) and hi == pytest.approx(ref[1], abs=1.0 / 48)
    assert 48 <= n_eff < failed.size
    with pytest.raises(ValueError, match="do not form blocks of 5"):
        block_wilson_interval(failed[:-1], d + 2)


def test_the_description_of_an_output_is_that_of_the_sample() -> None:
    # Five launches' gaps: the standard library's statistics module gives the sample mean and the sample
    # standard deviation (n - 1 in the denominator), and the mean's 95 % interval is mean +- 1.96 sd / sqrt(n).
    import statistics as stdlib

    gaps = [0.0101, 0.0097, 0.0104, 0.0099, 0.0092]
    rows = [{"status": "ok", "failures": "", "a": float(k), "min_gap_m": g} for k, g in enumerate(gaps)]
    out = summarize(rows, ["a"], rtol=1e-8, atol=1e-10)["outputs"]["min_gap_m"]
    sd, mean = stdlib.stdev(gaps), stdlib.fmean(gaps)
    assert out["n"] == 5 and out["sd"] == pytest.approx(sd, rel=1e-12) and out["mean"] == pytest.approx(mean)
    assert out["mean_ci95"] == pytest.approx([mean - 1.959963984540054 * sd / 5**0.5,
                                              mean + 1.959963984540054 * sd / 5**0.5], rel=1e-9)
    assert out["quantiles"]["0.5"] == pytest.approx(stdlib.median(gaps))


def test_round_off_rule():
    # The rule's two terms, each by itself at its boundary (rtol |mean| for a large mean, atol near 0).
    assert is_round_off(1e-7, 10.0, 1e-8, 1e-10) and not is_round_off(1.1e-7 + 1e-10, 10.0, 1e-8, 1e-10)
    assert is_round_off(1e-10, 0.0, 1e-8, 1e-10) and not is_round_off(2e-10, 0.0, 1e-8, 1e-10)


def test_constant_outputs_get_no_sensitivities_and_unresolved_sobol_indices_are_flagged():
    # Synthetic rows of a Saltelli design with d = 2: min_gap_m = x0 exactly, so S1 = ST = 1 for x0 and 0 for
    # x1 (analytic); the release speed is 15 m/s plus noise of 1e-12 relative, below rtol = 1e-8.
    d, blocks = 2, 64
    x = unit_design(blocks * (d + 2), d, 3, "saltelli")
    noise = np.random.default_rng(1).standard_normal(len(x))
    rows = [{"status": "ok", "failures": "", "a": float(u[0]), "b": float(u[1]), "min_gap_m": float(u[0]),
             "release_speed_mps": 15.0 * (1.0 + 1e-12 * e)} for u, e in zip(x, noise, strict=True)]
    out = summarize(rows, ["a", "b"], sampling="saltelli", rtol=1e-8, atol=1e-10)
    assert out["constant_outputs"] == ["release_speed_mps"]
    assert out["outputs"]["release_speed_mps"]["constant"] and not out["outputs"]["min_gap_m"]["constant"]
    assert "release_speed_mps" not in out["spearman"] and "release_speed_mps" not in out["sobol"]
    sobol = out["sobol"]["min_gap_m"]
    for index in ("S1", "ST"):
        assert sobol[index]["a"] == pytest.approx(1.0, abs=sobol[f"{index}_conf"]["a"])
        assert sobol[f"{index}_unresolved"] == {"a": False, "b": True}
    assert out["failure"]["any"]["effective_samples"] == blocks  # no failures: one sample per block
    assert out["spearman"]["min_gap_m"]["a"] == pytest.approx(1.0)


def _correlated(rho, other="levitation.decay_length_m"):
    return {"uncertainty": {
        "levitation.reference_force_N": {"distribution": "normal", "sd": 1.4, "correlation": {other: rho}},
        "levitation.decay_length_m": {"distribution": "normal", "sd": 2e-4}}}


def test_correlated_normals_have_the_requested_correlation():
    # Normal marginals through a Gaussian copula are bivariate normal with correlation rho; the sample
    # correlation of n = 4000 has a standard error (1 - rho^2) / sqrt(n) = 0.0044, so 0.02 is 4.5 of them.
    from catapult.studies import design_values

    study = load_study(_correlated(-0.85))
    values = design_values(study, 4000, 3, "random")
    assert np.corrcoef(values.T)[0, 1] == pytest.approx(-0.85, abs=0.02)
    assert np.std(values[:, 0]) == pytest.approx(1.4, rel=0.05)
    independent = design_values(load_study({"uncertainty": {
        k: {kk: vv for kk, vv in v.items() if kk != "correlation"} for k, v in _correlated(0.5)["uncertainty"].items()
    }}), 4000, 3, "random")
    assert abs(np.corrcoef(independent.T)[0, 1]) < 0.05


@pytest.mark.parametrize(("rho", "other", "says"), [
    (1.0, "levitation.decay_length_m", "in (-1, 1)"),
    (0.3, "cart.mass_kg", "another field"),
    (0.3, "levitation.reference_force_N", "another field"),
])
def test_bad_correlations_are_refused(rho, other, says):
    with pytest.raises(UncertaintyError, match=re.escape(says)) as info:
        load_study(_correlated(rho, other))
    assert info.value.field == "levitation.reference_force_N"


def test_correlations_must_form_a_positive_definite_matrix():
    table = {f: {"distribution": "normal", "relative_sd": 0.1} for f in
             ("cart.mass_kg", "uav.mass_kg", "levitation.reference_force_N")}
    table["cart.mass_kg"]["correlation"] = {"uav.mass_kg": 0.9, "levitation.reference_force_N": 0.9}
    table["uav.mass_kg"]["correlation"] = {"levitation.reference_force_N": -0.9}
    with pytest.raises(UncertaintyError, match="positive definite"):
        load_study({"uncertainty": table})


def test_a_correlation_in_a_one_field_table_says_there_is_no_other_field():
    from catapult.studies.uncertainty import correlation_matrix

    table = {"cart.mass_kg": {"distribution": "normal", "sd": 0.1, "correlation": {"uav.mass_kg": 0.5}}}
    with pytest.raises(UncertaintyError) as info:
        correlation_matrix(table)
    assert info.value.field == "cart.mass_kg"
    assert str(info.value).endswith("expected another uncertain field, and this table has no other")
