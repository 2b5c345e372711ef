"""The same launch through every transcription and both solvers (rockit's cross-method test), full 6-DOF model.

Independent answers: each method is the other's reference. The default catapult, minimal peak acceleration
alone, N = 30: multiple shooting (RK4) and Radau and Legendre collocation discretise the dynamics
differently (errors O(h^4) and O(h^5..6)) and impose the peak epigraph at their own nodes and interior
points; the objectives agree to 1e-3 relative (the brief's tolerance; measured ~2e-4). IPOPT and fatrop
solve the same NLP from the same start and reach the same optimum to 1e-6 relative (measured 2e-15).
"""

from __future__ import annotations

import numpy as np
import pytest

from catapult.optimal_control import (
    DirectCollocation,
    HessianApproximation,
    Integration,
    LaunchOptimizer,
    LaunchProblem,
    MultipleShooting,
    Objective,
    Solver,
    SolverChoice,
    TranscriptionChoice,
    reachable_speed_bound,
)

#: The whole cross-method comparison solves a dozen full NLPs (~10 s): run by `make test-slow` and CI.
pytestmark = pytest.mark.slow

PROBLEM = LaunchProblem(objective={Objective.PEAK_ACCELERATION: 1.0})


@pytest.fixture(scope="module")
def solutions() -> dict:
    return {t: LaunchOptimizer(PROBLEM, t.make(30)).solve()
            for t in (TranscriptionChoice.RADAU, TranscriptionChoice.LEGENDRE, TranscriptionChoice.MULTIPLE_SHOOTING)}


def test_transcriptions_agree(solutions: dict) -> None:
    reference = solutions[TranscriptionChoice.RADAU]
    assert all(r.success for r in solutions.values())
    for transcription, result in solutions.items():
        assert result.objective == pytest.approx(reference.objective, rel=1e-3), transcription
        assert result.release_speed_mps == pytest.approx(PROBLEM.target, abs=1e-6)
    # Physical sanity against an analytic answer: at least v^2 / (2 L), the point-mass minimum, and not far
    # above it on this catapult (the pitch dynamics cost little); below the reachability bound.
    point_mass = PROBLEM.target**2 / (2 * PROBLEM.config.track.powered_length_m)
    assert point_mass * (1 - 1e-3) <= reference.objective <= 1.05 * point_mass
    assert PROBLEM.target < reachable_speed_bound(PROBLEM.config)


def test_ipopt_and_fatrop_agree(solutions: dict) -> None:
    fatrop = LaunchOptimizer(PROBLEM, TranscriptionChoice.RADAU.make(30), Solver(choice=SolverChoice.FATROP)).solve()
    ipopt = solutions[TranscriptionChoice.RADAU]
    assert fatrop.success and fatrop.stats.solver == "fatrop"
    # The same NLP (same transcription, N, start) to the same tolerance: the same local optimum, the objective
    # and the release time to 1e-6 relative (a margin on the solvers' 1e-8 stopping tolerance; measured 2e-15).
    assert fatrop.objective == pytest.approx(ipopt.objective, rel=1e-6)
    assert fatrop.release_time_s == pytest.approx(ipopt.release_time_s, rel=1e-6)


def test_profile_of_the_solution_respects_its_bounds(solutions: dict) -> None:
    config, limits = PROBLEM.config, PROBLEM.limits()
    for result in solutions.values():
        p = result.profile
        assert abs(p.thrust_N[0]) <= 1e-12  # thrust_starts_at_zero (an equality bound; the SQP's QP holds it to 3e-15)
        assert np.all(p.thrust_N >= -1e-6) and np.all(p.thrust_N <= config.motor.max_force_N + 1e-6)
        assert np.all(np.abs(p.thrust_rate_Nps) <= config.motor.max_slew_Nps * (1 + 1e-8) + 1e-6)
        assert np.all(p.power_W <= config.motor.max_power_W * (1 + 1e-8))
        assert np.all(p.gaps_m >= limits.min_gap_m - 1e-8) and np.all(p.gaps_m <= limits.max_gap_m + 1e-8)
        assert np.all(p.uav_accel_mps2 <= limits.max_uav_accel_mps2 * (1 + 1e-8))
        assert np.all(p.hook_force_N <= config.uav.max_hook_force_N * (1 + 1e-8))
        assert result.release_position_m <= config.track.powered_length_m + 1e-6
        assert result.braking is not None
        assert abs(result.braking.speed_mps[-1]) < 1e-6
        assert result.stop_position_m <= config.track.powered_length_m + config.track.braking_length_m + 1e-6
        assert np.all(result.braking.brake_force_N <= config.motor.max_brake_force_N * (1 + 1e-8))


@pytest.mark.slow
def test_multiple_shooting_with_cvodes_agrees_with_collocation() -> None:
    # CVODES (variable step, rtol 1e-8) per interval, quasi-Newton Hessian (CVODES's second-order
    # sensitivities make the exact Hessian ~5x slower still). Same thrust parametrisation as Radau at N = 6;
    # the path constraints differ (nodes only against nodes and collocation points): objectives within 1e-3.
    problem = LaunchProblem()
    cvodes = LaunchOptimizer(problem, MultipleShooting(N=6, integration=Integration.CVODES, braking_intervals=4),
                             Solver(hessian=HessianApproximation.LIMITED_MEMORY, tolerance=1e-6)).solve()
    radau = LaunchOptimizer(problem, DirectCollocation(N=6, braking_intervals=4)).solve()
    assert cvodes.peak_accel_mps2 == pytest.approx(radau.peak_accel_mps2, rel=1e-3)
    # CVODES integrates the piecewise-linear thrust as accurately as the simulation does.
    assert abs(cvodes.verify().release_speed_mismatch_mps) < 1e-6
