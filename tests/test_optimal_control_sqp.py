"""The SQP solver (catapult.optimal_control.sqp): sqpmethod with HPIPM on the stage-wise multiple-shooting NLP.

References:

* IPOPT on the same NLP (the same ``MultipleShooting`` transcription, bounds, parameters and cold guess; another
  algorithm, interior point with MUMPS): the SQP's optimum, braking included, has the same peak acceleration,
  objective and release time to 1e-6 relative (the brief's tolerance; measured 1e-8 at N = 20);
* the KKT conditions themselves (:func:`~catapult.optimal_control.solver.kkt_residual`, from the NLP's
  derivatives, not from the solver): at most 1e-6 at the SQP's optimum;
* the closed-form eigendecomposition of ``[[a, b], [b, a]]`` (eigenvectors ``(1, +-1) / sqrt 2``, eigenvalues
  ``a +- b``) for the clipped Hessian blocks, to 1e-12;
* the refusals: collocation (field ``solver``) before the NLP is built, a quasi-Newton Hessian (field
  ``hessian``), a Hessian that couples two stages.

The solves run on CasADi's virtual machine (``CATAPULT_COMPILE_NLP=0``, tests/conftest.py): the same iterates
as the compiled stages, without their first build.
"""

from __future__ import annotations

import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from catapult.cli.optimize import main
from catapult.errors import ExitCode
from catapult.optimal_control import (
    DirectCollocation,
    LaunchOptimizer,
    LaunchProblem,
    MultipleShooting,
    ProblemError,
    Solver,
    SolverChoice,
)
from catapult.optimal_control.sqp import BlockConvexifiedHessian


def _hessian_function(H: np.ndarray) -> ca.Function:
    """``(x, p, lam_f, lam_g) -> triu(H)`` with constant ``H`` (the signature of ``Assembly.hess_lag``)."""
    n = H.shape[0]
    x, p, lam_f, lam_g = ca.MX.sym("x", n), ca.MX.sym("p", 1), ca.MX.sym("lam_f"), ca.MX.sym("lam_g", 1)
    triu = ca.DM(ca.Sparsity.upper(n), ca.DM(H)[ca.Sparsity.upper(n)].nonzeros()) if n else ca.DM(0, 0)
    return ca.Function("block_hessian", [x, p, lam_f, lam_g], [ca.sparsify(triu)])


def test_stage_blocks_are_clipped_by_their_eigenvalues() -> None:
    a, b, margin = 1.0, 2.0, 1e-3
    H = np.zeros((5, 5))
    H[:2, :2] = [[a, b], [b, a]]  # eigenvalues 3 and -1: the second clipped to the margin
    H[2:, 2:] = np.diag([4.0, 5.0, 6.0])  # already positive definite: unchanged
    clip = BlockConvexifiedHessian(_hessian_function(H), [2, 3], margin)
    out = np.array(ca.DM(clip(np.zeros(5), 0.0, 1.0, 0.0)))
    plus, minus = np.array([1.0, 1.0]) / np.sqrt(2.0), np.array([1.0, -1.0]) / np.sqrt(2.0)
    expected = np.zeros((5, 5))
    expected[:2, :2] = (a + b) * np.outer(plus, plus) + margin * np.outer(minus, minus)
    expected[2:, 2:] = H[2:, 2:]
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-12)
    assert clip.clipped == 1
    assert clip.sparsity_out(0).nnz() == 4 + 9  # full symmetric blocks, nothing between them


def test_a_hessian_coupling_two_stages_is_refused() -> None:
    H = np.eye(4)
    H[1, 2] = H[2, 1] = 0.5  # couples the first block's last variable to the second block's first
    with pytest.raises(ValueError, match="couples two stages"):
        BlockConvexifiedHessian(_hessian_function(H), [2, 2])
    with pytest.raises(ValueError, match="cover 3 variables: expected 4"):
        BlockConvexifiedHessian(_hessian_function(np.eye(4)), [1, 2])


def test_sqp_with_collocation_is_refused_before_building() -> None:
    with pytest.raises(ProblemError, match="multiple-shooting NLP only") as error:
        LaunchOptimizer(LaunchProblem(), DirectCollocation(N=4), Solver(choice=SolverChoice.SQP))
    assert error.value.field == "solver"
    with pytest.raises(ProblemError, match="sqp supports only 'exact'") as error:
        Solver(choice="sqp", hessian="limited-memory")
    assert error.value.field == "hessian"


def test_cli_sqp_with_collocation_exits_2(tmp_path: Path, capfd) -> None:
    code = main(["--solver", "sqp", "--transcription", "radau", "-N", "4", "--json", "--out", str(tmp_path / "o")])
    out, err = capfd.readouterr()
    reply = json.loads(out)
    assert code == ExitCode.BAD_INPUT and reply["exit_code"] == ExitCode.BAD_INPUT
    assert "solver = 'sqp'" in reply["error"] and len(err.splitlines()) == 1
    assert not (tmp_path / "o").exists()  # refused before any work


@pytest.mark.slow  # about 7 s on the virtual machine: two NLPs built, two SQP and two IPOPT solves
def test_sqp_reaches_ipopts_optimum_with_braking_from_the_cold_guess() -> None:
    problem = LaunchProblem(braking=True)
    transcription = MultipleShooting(N=20)
    optimizer = LaunchOptimizer(problem, transcription, Solver(choice=SolverChoice.SQP))
    reference = LaunchOptimizer(problem, transcription, Solver(choice=SolverChoice.IPOPT))
    sqp, ipopt = optimizer.solve(), reference.solve()
    assert sqp.success and sqp.stats.solver == "sqp" and sqp.stats.return_status == "Solve_Succeeded"
    assert sqp.stats.iterations > 0 and not sqp.stats.warm_start
    assert sqp.stats.kkt_residual is not None and sqp.stats.kkt_residual < 1e-6
    assert sqp.braking is not None  # the braking phase is part of the solved NLP
    assert sqp.peak_accel_mps2 == pytest.approx(ipopt.peak_accel_mps2, rel=1e-6)
    assert sqp.objective == pytest.approx(ipopt.objective, rel=1e-6)
    assert sqp.release_time_s == pytest.approx(ipopt.release_time_s, rel=1e-6)
    # a warm re-solve for a higher target, from each solver's own optimum, reaches the same optimum
    faster = problem.replace(target_speed_mps=problem.target + 0.5)
    warm, warm_ipopt = optimizer.solve(faster, warm_start=sqp), reference.solve(faster, warm_start=ipopt)
    assert warm.success and warm.stats.warm_start and warm.stats.kkt_residual < 1e-6
    assert warm.peak_accel_mps2 == pytest.approx(warm_ipopt.peak_accel_mps2, rel=1e-6)
