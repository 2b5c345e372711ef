"""The variable scales of each solve (catapult.optimal_control.nlp.Scales, the tail of the NLP's parameters).

References:

* a fresh build: the optimum of problem B solved on an optimizer built for problem A (other scales) equals the
  optimum of B on an optimizer built for B, to 1e-8 relative in the peak acceleration, with the same active set
  (measured: bitwise the same iterates, since the scales of a solve are its parameters and nothing else differs);
* exact identities of a change of variables: a point rescaled from one set of scales to another is the same
  physical point (``unpack``), the NLP's own graph evaluated there in the new scales gives the same objective and
  the same physical rows (the scaled rows times the new row scales), and the Lagrangian's terms
  ``lam_g' g`` and ``lam_x' w`` are unchanged; to 1e-12 relative (round-off of the products);
* the same-scale warm start: a warm start from an optimum in other scales (rescaled to the new problem's) takes
  no more iterations than the same start kept in its own scales (``solve(..., scales=...)``), and both reach the
  same optimum to 1e-8 relative (the SQP's tolerance 1e-8 on the scaled NLP);
* the refusals of bad scales, naming the field.

The solves run on CasADi's virtual machine (``CATAPULT_COMPILE_NLP=0``, tests/conftest.py).
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from catapult.optimal_control import LaunchOptimizer, LaunchProblem, MultipleShooting, ProblemError, Scales, Solver

N = 20  # the intervals of the shared fixtures ``sqp`` and ``optimum`` (tests/conftest.py)


@pytest.fixture(scope="module")
def other() -> LaunchProblem:
    """A problem with other scales than the default one (:meth:`Scales.for_problem` follows the target)."""
    return LaunchProblem(target_speed_mps=16.0)


def _active(result) -> list[tuple]:
    return sorted((a.kind.value, a.phase.value, a.stage, a.point, a.side.value) for a in result.active)


@pytest.mark.slow  # a second SQP optimizer built and two cold solves (about 4 s, VM)
def test_a_problem_solves_in_its_own_scales_on_an_optimizer_built_for_another(sqp, optimum, other) -> None:
    assert not Scales.for_problem(other).same_as(optimum.raw.scales)
    here = sqp.solve(other)
    fresh = LaunchOptimizer(other, MultipleShooting(N=N), Solver(choice="sqp")).solve()
    assert here.raw.scales.same_as(Scales.for_problem(other)) and fresh.raw.scales.same_as(here.raw.scales)
    assert here.success and fresh.success
    np.testing.assert_allclose(here.peak_accel_mps2, fresh.peak_accel_mps2, rtol=1e-8)
    assert _active(here) == _active(fresh) and _active(here)
    assert here.stats.iterations == fresh.stats.iterations


@pytest.mark.slow  # the fixtures' cold solve (about 2 s, VM)
def test_a_rescaled_point_is_the_same_physical_point_in_the_nlp(sqp, optimum, other) -> None:
    nlp, raw = sqp.nlp, optimum.raw
    old, new = raw.scales, Scales.for_problem(other)
    w, lam_x, lam_g = nlp.rescaled(raw.w, raw.lam_x, raw.lam_g, old, new)
    a, b = nlp.unpack(raw.w, old), nlp.unpack(w, new)
    for name in ("powered_z", "thrust_rate", "braking_z", "brake_force"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-12, atol=0, err_msg=name)
    assert b.duration_s == pytest.approx(a.duration_s, rel=1e-12)
    fg = ca.Function("fg", [nlp.nlp["x"], nlp.nlp["p"]], [nlp.nlp["f"], nlp.nlp["g"]])
    problem = optimum.problem
    f_old, g_old = (np.asarray(v, dtype=float).ravel() for v in fg(raw.w, nlp.parameters(problem, old)))
    f_new, g_new = (np.asarray(v, dtype=float).ravel() for v in fg(w, nlp.parameters(problem, new)))
    assert f_new[0] == pytest.approx(f_old[0], rel=1e-12)
    physical_old, physical_new = g_old * nlp.row_scales(old), g_new * nlp.row_scales(new)
    np.testing.assert_allclose(physical_new, physical_old, rtol=1e-12, atol=1e-12 * np.abs(physical_old).max())
    assert float(lam_g @ g_new) == pytest.approx(float(raw.lam_g @ g_old), rel=1e-10)
    assert float(lam_x @ w) == pytest.approx(float(raw.lam_x @ raw.w), rel=1e-10)  # the bounds' term likewise
    # the dynamics rows are scaled by the states' scales, which moved with the target: the scaled rows differ
    assert not np.allclose(nlp.row_scales(old), nlp.row_scales(new))
    # the same scales: the arrays themselves, untouched
    same = nlp.rescaled(raw.w, raw.lam_x, raw.lam_g, old, old)
    assert same[0] is raw.w and same[1] is raw.lam_x and same[2] is raw.lam_g


@pytest.mark.slow  # two warm solves (about 2 s, VM)
def test_a_warm_start_across_scales_takes_the_iterations_of_a_same_scale_one(sqp, optimum, other) -> None:
    across = sqp.solve(other, warm_start=optimum)  # the optimum rescaled to the new problem's scales
    kept = sqp.solve(other, warm_start=optimum, scales=optimum.raw.scales)  # solved in the optimum's own
    assert across.raw.scales.same_as(Scales.for_problem(other)) and kept.raw.scales.same_as(optimum.raw.scales)
    assert across.success and kept.success
    assert across.stats.iterations <= kept.stats.iterations
    np.testing.assert_allclose(across.peak_accel_mps2, kept.peak_accel_mps2, rtol=1e-8)


@pytest.mark.slow  # the fixtures (about 2 s, VM)
def test_bad_scales_are_refused_naming_the_field(sqp, optimum) -> None:
    with pytest.raises(ProblemError, match="scales = dict: expected a Scales") as error:
        sqp.solve(scales={})
    assert error.value.field == "scales"
    s = optimum.raw.scales
    short = Scales(s.powered_state[:-1], s.powered_control, s.braking_state, s.braking_control)
    with pytest.raises(ProblemError, match=r"scales has 29 entries: expected 30") as error:
        sqp.solve(scales=short)
    assert error.value.field == "scales"



def test_scales_are_finite_positive_and_read_only() -> None:
    # A scale of 0, a negative or a NaN one would divide the NLP's variables by nothing (NaN optima, or CasADi's
    # own errors naming no field): refused, naming the part and the entry; the parts cannot be changed in place
    # under a stored solution that is read in them.
    good = Scales.for_problem(LaunchProblem())
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        control = good.powered_control.copy()
        control[0] = bad
        with pytest.raises(ProblemError, match=r"scales\.powered_control\[0\]") as info:
            dataclasses.replace(good, powered_control=control)
        assert info.value.field == "scales.powered_control"
    with pytest.raises(ValueError, match="read-only"):
        good.braking_state[0] = 99.0
