"""The real-time update (LaunchOptimizer.update): a fixed number of full SQP steps from a previous optimum.

References:

* CasADi's own ``sqpmethod`` (HPIPM, the same convexified Hessian, no line search, ``max_iter`` 1 and 2), built
  here on the same NLP: another implementation of the same full SQP steps, which ``update`` takes as the
  preparation and feedback phases of :mod:`catapult.optimal_control.realtime`; the points agree to 1e-12
  (measured: bitwise);
* the converged optimum of the same NLP, solved by the SQP with its line search from the same warm start (another
  path through the solver: globalised, run to its tolerance): three full steps reach it to 1e-6 relative in the
  peak acceleration and the objective (measured 1e-9 at N = 20);
* Newton's local convergence (the SQP with the exact Hessian is Newton's method on the KKT conditions): from a
  nearby optimum each step squares the error up to a constant, so the constraint violation after two steps is
  below the violation after one raised to the power 1.5 (a loose form of the quadratic rate that holds while
  the clipped Hessian blocks are exact near the optimum);
* the KKT conditions at the optimum itself: a zero-target change is already converged, so no step is taken and
  the point is returned unchanged (exactly);
* the refusals, each naming its field: an optimizer whose solver is not the SQP, steps < 1, no previous optimum,
  an optimum of another NLP.

The solves run on CasADi's virtual machine (``CATAPULT_COMPILE_NLP=0``, tests/conftest.py).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from catapult.optimal_control import LaunchOptimizer, LaunchProblem, MultipleShooting, ProblemError, Scales, Solver
from catapult.optimal_control.sqp import sqp_options

N = 20  # the intervals of the shared fixtures ``sqp`` and ``optimum`` (tests/conftest.py)


@pytest.fixture(scope="module")
def faster(optimum) -> LaunchProblem:
    return optimum.problem.replace(target_speed_mps=optimum.problem.target + 0.5)


@pytest.mark.slow  # an SQP optimizer built, one cold and one warm solve, three updates (about 4 s, VM)
def test_three_steps_reach_the_converged_optimum_and_each_step_squares_the_error(sqp, optimum, faster) -> None:
    converged = sqp.solve(faster, warm_start=optimum)
    updates = [sqp.update(faster, optimum, steps=k) for k in (1, 2, 3)]
    assert [u.stats.iterations for u in updates] == [1, 2, 3]
    assert not updates[0].stats.success and updates[0].stats.return_status == "Maximum_Iterations_Exceeded"
    v1, v2, v3 = (u.stats.constraint_violation for u in updates)
    assert v1 > 1e-6  # the first step starts away from the new optimum
    assert v2 < v1 ** 1.5 and v3 < v2 ** 1.5
    last = updates[-1]
    assert last.stats.kkt_residual < 1e-6
    np.testing.assert_allclose(last.peak_accel_mps2, converged.peak_accel_mps2, rtol=1e-6)
    np.testing.assert_allclose(last.objective, converged.objective, rtol=1e-6)
    # updates chain: a step from a one-step update is the second step
    chained = sqp.update(faster, updates[0], steps=1)
    np.testing.assert_allclose(chained.raw.w, updates[1].raw.w, rtol=0, atol=1e-9)


@pytest.mark.slow  # a sqpmethod built, two of its runs and two updates (about 3 s, VM)
@pytest.mark.parametrize("steps", [1, 2])
def test_the_update_takes_sqpmethods_full_steps(sqp, optimum, faster, steps) -> None:
    nlp = sqp.nlp
    reference = ca.nlpsol("reference", "sqpmethod", nlp.nlp, sqp_options(
        nlp, tolerance=sqp.solver.tolerance, max_iterations=steps, verbose=False, options={"max_iter_ls": 0}))
    # in the scales of the point it starts from (the faster target's own differ), time-scaled as update does
    scales = optimum.raw.scales
    assert not Scales.for_problem(faster).same_as(scales)
    lbx, ubx, lbg, ubg = nlp.bounds(faster, scales)
    x0 = nlp.time_scaled(optimum.raw.w, faster.target / optimum.problem.target, scales)
    out = reference(x0=x0, lam_x0=optimum.raw.lam_x, lam_g0=optimum.raw.lam_g, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                    p=nlp.parameters(faster, scales))
    assert reference.stats()["iter_count"] == steps
    updated = sqp.update(faster, optimum, steps=steps)
    assert updated.stats.iterations == steps and updated.raw.scales.same_as(scales)
    for name, mine in (("x", updated.raw.w), ("lam_g", updated.raw.lam_g), ("lam_x", updated.raw.lam_x),
                       ("g", updated.raw.g)):
        theirs = np.asarray(out[name], dtype=float).ravel()
        np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-12 * max(1.0, np.abs(theirs).max()), err_msg=name)


@pytest.mark.slow  # the fixtures' cold solve (about 2 s, VM)
def test_an_update_at_the_optimum_takes_no_step(sqp, optimum) -> None:
    same = sqp.update(optimum.problem, optimum, steps=2)
    assert same.stats.success and same.stats.iterations == 0
    np.testing.assert_array_equal(same.raw.w, optimum.raw.w)
    assert same.stats.constraint_violation <= 1e-8
    assert same.stats.warm_start


@pytest.mark.slow  # builds the SQP's NLP (about 1 s, VM)
def test_bad_updates_are_refused_naming_the_field(sqp, optimum) -> None:
    for steps in (0, -1, 1.5, True):
        with pytest.raises(ProblemError, match=f"steps = {steps!r}: expected an integer >= 1") as error:
            sqp.update(optimum.problem, optimum, steps=steps)
        assert error.value.field == "steps"
    with pytest.raises(ProblemError, match="previous = NoneType: expected an OptimalLaunch") as error:
        sqp.update(optimum.problem, None)
    assert error.value.field == "previous"
    other = LaunchOptimizer(LaunchProblem(), MultipleShooting(N=N + 1), Solver(choice="sqp"))
    with pytest.raises(ProblemError, match=f"previous has {optimum.raw.w.size} variables: expected") as error:
        other.update(optimum.problem, optimum)
    assert error.value.field == "previous"


@pytest.mark.slow  # builds an IPOPT NLP (about 1 s)
def test_an_update_needs_the_sqp(optimum) -> None:
    ipopt = LaunchOptimizer(LaunchProblem(), MultipleShooting(N=N), Solver(choice="ipopt"))
    with pytest.raises(ProblemError, match="solver = 'ipopt': a real-time update takes SQP steps") as error:
        ipopt.update(optimum.problem, optimum)
    assert error.value.field == "solver"


@pytest.mark.slow  # an IPOPT solver on the SQP's NLP (about 3 s, VM)
def test_another_solver_on_the_same_nlp_reaches_the_same_optimum(sqp, optimum) -> None:
    # Reference: the SQP's own optimum of this NLP; IPOPT (interior point, another algorithm) on the same NLP,
    # bounds and start ends at the same local optimum to 1e-6 relative (the solvers' tolerances are 1e-8).
    ipopt = sqp.solve(optimum.problem, solver=Solver(choice="ipopt"))
    assert ipopt.stats.solver == "ipopt" and ipopt.success
    np.testing.assert_allclose(ipopt.peak_accel_mps2, optimum.peak_accel_mps2, rtol=1e-6)
    with pytest.raises(ProblemError, match="solver = 'fatrop': this NLP was built for sqp") as error:
        sqp.solve(optimum.problem, solver=Solver(choice="fatrop"))
    assert error.value.field == "solver"


@pytest.mark.slow  # two one-step updates (about 1 s, VM)
def test_an_update_without_the_kkt_check_is_the_same_step(sqp, optimum, faster) -> None:
    # Reference: the same update with its KKT check; the check only reads the point, so the step, its violation
    # (the solver's own rows and bounds against kkt_residual's re-evaluation) agree, and the residual is left out.
    assessed = sqp.update(faster, optimum, steps=1)
    quick = sqp.update(faster, optimum, steps=1, assess=False)
    np.testing.assert_array_equal(quick.raw.w, assessed.raw.w)
    assert quick.stats.kkt_residual is None and assessed.stats.kkt_residual is not None
    assert quick.stats.constraint_violation == assessed.stats.constraint_violation
    # the violation is a part of the residual (which re-evaluates the rows: equal to rounding)
    assert assessed.stats.kkt_residual >= assessed.stats.constraint_violation * (1 - 1e-12)


@pytest.mark.slow  # an SQP optimizer with loose tolerances, a cold solve and three updates (about 3 s, VM)
def test_an_update_judges_the_point_it_reaches_with_the_solvers_tolerances(optimum) -> None:
    # The same point gets the same verdict whether the steps ran out on it (judged after the last step) or the
    # convergence test before the next step accepted it: both with the solver's own tol_pr and tol_du (here loose,
    # set through Solver.options), so a one-step update that reaches them succeeds as a two-step one does.
    loose = LaunchOptimizer(optimum.problem, MultipleShooting(N), Solver(choice="sqp", options={"tol_pr": 1e-3,
                                                                                                "tol_du": 1e-1}))
    start = loose.solve()
    near = start.problem.replace(target_speed_mps=start.problem.target + 0.1)
    one, two = loose.update(near, start, steps=1), loose.update(near, start, steps=2)
    assert two.stats.iterations == 1 and two.stats.success  # the test before the second step accepted the first
    assert np.array_equal(one.raw.w, two.raw.w)
    assert one.stats.constraint_violation < 1e-3 and one.stats.kkt_residual < 1e-1
    assert one.stats.success and one.stats.return_status == "Solve_Succeeded"
