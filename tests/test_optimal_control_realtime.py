"""The real-time iteration split in two (LaunchOptimizer.prepare, PreparedUpdate.feedback).

References:

* ``LaunchOptimizer.update``, whose steps are checked against CasADi's ``sqpmethod`` taking the same full steps
  (tests/test_optimal_control_update.py): ``prepare(previous, problem).feedback(problem)`` and ``update(problem,
  previous)`` agree bitwise for a slower target (neither time-scales) and a faster one (both time-scale the point
  first), both in the scales of ``previous`` (the new target's own scales differ);
* Newton's local convergence, as in ``tests/test_optimal_control_update.py``: feedback steps chained (each
  prepared at the last) square the error up to a constant (``v2 < v1^1.5``), and reach the optimum of a
  converged solve from the same start (the SQP with its line search) to 1e-6 relative in the peak acceleration;
* a QP that HPIPM reports failed: no step, the plan where it was, the QP's status in the result;
* the refusals, each naming its field: another solver than the SQP, no previous solution, a problem whose model
  parameters differ from the prepared one's (the linearisation does not hold for it).

The solves run on CasADi's virtual machine (``CATAPULT_COMPILE_NLP=0``, tests/conftest.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from catapult.model.parameters import with_values
from catapult.optimal_control import (
    LaunchOptimizer,
    LaunchProblem,
    MultipleShooting,
    PreparedUpdate,
    ProblemError,
    Solver,
)

N = 20  # the intervals of the shared fixtures ``sqp`` and ``optimum`` (tests/conftest.py)


@pytest.mark.slow  # an SQP optimizer built, a cold solve, two updates and two feedbacks (about 4 s, VM)
@pytest.mark.parametrize("change", [-0.5, 0.5])
def test_prepare_then_feedback_is_the_update_step(sqp, optimum, change) -> None:
    problem = optimum.problem.replace(target_speed_mps=optimum.problem.target + change)
    updated = sqp.update(problem, optimum, steps=1)
    prepared = sqp.prepare(optimum, problem)
    assert isinstance(prepared, PreparedUpdate) and prepared.preparation_time_s > 0.0
    fed = prepared.feedback(problem)
    np.testing.assert_array_equal(fed.raw.w, updated.raw.w)
    np.testing.assert_array_equal(fed.raw.lam_g, updated.raw.lam_g)
    assert fed.raw.scales.same_as(optimum.raw.scales) and updated.raw.scales.same_as(optimum.raw.scales)
    assert fed.stats.iterations == 1 and fed.stats.warm_start and fed.stats.solver == "sqp"
    assert fed.stats.constraint_violation == pytest.approx(updated.stats.constraint_violation, rel=1e-9)
    assert fed.stats.success is updated.stats.success is False  # one step from a changed target is not converged
    assert fed.stats.return_status == "Maximum_Iterations_Exceeded"
    if change < 0:  # neither time-scales: the linearisation at the previous point as it is serves both
        unscaled = sqp.prepare(optimum).feedback(problem)
        np.testing.assert_array_equal(unscaled.raw.w, updated.raw.w)


@pytest.mark.slow  # the fixtures, four prepared steps and a warm solve (about 4 s, VM)
def test_chained_feedback_converges_at_newtons_rate_to_the_solved_optimum(sqp, optimum) -> None:
    faster = optimum.problem.replace(target_speed_mps=optimum.problem.target + 0.5)
    converged = sqp.solve(faster, warm_start=optimum)
    current, violations = optimum, []
    for k in range(4):
        current = sqp.prepare(current, faster if k == 0 else None).feedback(faster)
        violations.append(current.stats.constraint_violation)
    v1, v2, v3, _ = violations
    assert v1 > 1e-6 and v2 < v1 ** 1.5 and v3 < v2 ** 1.5
    assert current.stats.success and current.stats.return_status == "Solve_Succeeded"
    assert current.stats.kkt_residual < 1e-6
    np.testing.assert_allclose(current.peak_accel_mps2, converged.peak_accel_mps2, rtol=1e-6)
    # one preparation serves several feedbacks: each from the same linearisation, the same as a fresh one
    prepared = sqp.prepare(optimum, faster)
    first, again = prepared.feedback(faster), prepared.feedback(faster, assess=False)
    np.testing.assert_array_equal(first.raw.w, again.raw.w)
    assert again.stats.kkt_residual is None and first.stats.kkt_residual is not None


@pytest.mark.slow  # builds an SQP and an IPOPT NLP (about 2 s, VM)
def test_bad_preparations_and_feedbacks_are_refused_naming_the_field(sqp, optimum) -> None:
    with pytest.raises(ProblemError, match="previous = NoneType: expected an OptimalLaunch") as error:
        sqp.prepare(None)
    assert error.value.field == "previous"
    heavier = LaunchProblem(with_values(optimum.problem.config, {"uav.mass_kg": 2.5}))
    with pytest.raises(ProblemError, match=r"problem: uav\.mass_kg differ\(s\) from the prepared problem's") as error:
        sqp.prepare(optimum).feedback(heavier)
    assert error.value.field == "problem"
    ipopt = LaunchOptimizer(LaunchProblem(), MultipleShooting(N=N), Solver(choice="ipopt"))
    with pytest.raises(ProblemError, match="solver = 'ipopt': a real-time update takes SQP steps") as error:
        ipopt.prepare(optimum)
    assert error.value.field == "solver"


@pytest.mark.slow  # the fixtures (about 2 s, VM)
def test_a_failed_qp_leaves_the_plan_where_it_was_and_says_so(sqp, optimum, monkeypatch) -> None:
    # HPIPM reporting a failure (its status passed through): no step is taken from a QP that was not solved,
    # the result is the linearisation point itself, and its status names the QP's.
    prepared = sqp.prepare(optimum)
    real = sqp._real_time().qp

    class Failing:
        def __call__(self, **args):
            return real(**args)

        def stats(self):
            return {"success": False, "return_status": "MAX_ITER"}

    monkeypatch.setattr(sqp._real_time(), "qp", Failing())
    faster = optimum.problem.replace(target_speed_mps=optimum.problem.target + 0.5)
    result = prepared.feedback(faster)
    assert not result.stats.success and result.stats.return_status == "QP_failed: MAX_ITER"
    np.testing.assert_array_equal(result.raw.w, optimum.raw.w)


@pytest.mark.slow  # the fixtures' cold solve and two updates (about 2 s, VM)
def test_a_qp_failing_after_the_first_step_keeps_that_steps_point(sqp, optimum, monkeypatch) -> None:
    # Reference: the one-step update itself. When the second QP of a two-step update fails, the update returns the
    # point the first step reached (not a step from a failed QP), after one step, with the QP's status.
    faster = optimum.problem.replace(target_speed_mps=optimum.problem.target + 0.5)
    one = sqp.update(faster, optimum, steps=1)
    real = sqp._real_time().qp

    class FailingSecond:
        calls = 0

        def __call__(self, **args):
            FailingSecond.calls += 1
            return real(**args)

        def stats(self):
            return {"success": False, "return_status": "MAX_ITER"} if FailingSecond.calls >= 2 else real.stats()

    monkeypatch.setattr(sqp._real_time(), "qp", FailingSecond())
    two = sqp.update(faster, optimum, steps=2)
    assert FailingSecond.calls == 2
    assert not two.stats.success and two.stats.return_status == "QP_failed: MAX_ITER"
    assert two.stats.iterations == 1
    np.testing.assert_array_equal(two.raw.w, one.raw.w)
