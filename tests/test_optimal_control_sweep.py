"""Parametric re-solves: one NLP, warm starts along the speeds, a monotone trade-off, unreachable and
over-budget points recorded."""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

from catapult.model.parameters import CatapultConfig, with_values
from catapult.optimal_control import (
    LaunchOptimizer,
    LaunchProblem,
    MultipleShooting,
    ProblemError,
    parse_sweep_spec,
    reachable_speed_bound,
    stoppable_speed_bound,
    sweep,
)
from catapult.optimal_control.sweep import (
    INFEASIBLE_TARGET,
    LIKELY_INFEASIBLE,
    OVER_BUDGET,
    SKIPPED,
    SQP_HANDOVER_ITERATIONS,
    predicted_start,
    solve_order,
)


@pytest.fixture(scope="module")
def result():  # a five-point sweep at N = 30 with the default solver (the SQP): its tests run with the slow ones
    config = CatapultConfig()
    speeds = [12.0, 14.0, 16.0, 18.0, reachable_speed_bound(config) + 0.5]
    return sweep(config, target_speeds=speeds, powered_lengths=[config.track.powered_length_m], N=30)


@pytest.mark.slow
def test_peak_acceleration_rises_with_the_target(result) -> None:
    solved = [p for p in result.points if p.success]
    assert len(solved) == 4
    peaks = np.array([p.peak_accel_mps2 for p in solved])
    # Independent ordering: a higher release speed over the same track needs more acceleration, and each peak
    # is at least the point-mass minimum v^2 / (2 L) (to the 1e-3 the pitch dynamics and the ramp allow).
    assert np.all(np.diff(peaks) > 0)
    for p in solved:
        assert p.peak_accel_mps2 >= p.target_speed_mps**2 / (2 * p.powered_length_m) * (1 - 1e-3)


@pytest.mark.slow
def test_sweep_reuses_the_nlp_with_warm_starts(result) -> None:
    solved = {p.target_speed_mps: p for p in result.points if p.success}
    # Only the lowest target starts cold.
    assert [v for v, p in solved.items() if not p.warm_start] == [12.0]
    # Warm starts from the neighbouring solution need fewer iterations than the cold first solve, and each
    # stays within its budget (the SQP's handover budget, whatever the cold solve took).
    cold = solved[12.0].iterations
    warm = [p for p in solved.values() if p.warm_start]
    assert max(p.iterations for p in warm) < cold
    assert all(p.iteration_budget == SQP_HANDOVER_ITERATIONS for p in warm)  # the SQP's, then IPOPT's
    assert result.setup_time_s > 0 and result.solve_time_s == pytest.approx(sum(p.solve_time_s for p in result.points))


@pytest.mark.slow
def test_unreachable_target_is_recorded_not_raised(result) -> None:
    last = result.points[-1]
    assert last.status == INFEASIBLE_TARGET and not last.success and math.isnan(last.peak_accel_g)
    assert last.target_speed_mps > last.reachable_bound_mps
    table = result.table()
    assert "unreachable" in table and "peak along-track acceleration [g]" in table
    assert f"{result.points[0].peak_accel_g:.3f}" in table


def test_parse_sweep_spec() -> None:
    spec = parse_sweep_spec("target_speed=12:24:13,powered_length=6:10:3")
    assert spec["target_speeds"] == pytest.approx(tuple(np.linspace(12, 24, 13)))
    assert spec["powered_lengths"] == pytest.approx((6.0, 8.0, 10.0))
    assert parse_sweep_spec("target_speed=15") == {"target_speeds": (15.0,)}
    for bad in ("speed=12:24:13", "target_speed=12:24", "target_speed=12:24:x", "target_speed=-1",
                "target_speed=12:24:0"):
        with pytest.raises(ProblemError, match="--sweep item"):
            parse_sweep_spec(bad)


@pytest.mark.parametrize(("item", "says"), [
    ("target_speed=24:12:5", "START 24 is above STOP 12: expected START < STOP (target_speed=12:24:5 gives"),
    ("target_speed=12:12:3", "START = STOP = 12 gives 3 identical points: expected START < STOP, or the single "
                             "value target_speed=12"),
    ("powered_length=6:10:1", "COUNT 1 gives START 6 alone, not STOP 10: expected COUNT >= 2"),
])
def test_a_descending_or_degenerate_range_is_refused_saying_why(item: str, says: str) -> None:
    # Issue 21, item 8: np.linspace(24, 12, 5) and np.linspace(12, 12, 3) were accepted as they came.
    with pytest.raises(ProblemError, match=rf"^--sweep item '{item}': ") as info:
        parse_sweep_spec(f"{item}")
    assert says in str(info.value) and info.value.field == "--sweep"
    assert parse_sweep_spec("target_speed=12:12:1") == {"target_speeds": (12.0,)}  # one point, as written


def test_solve_order_walks_up_from_the_lowest() -> None:
    # Expected by hand: increasing speed, the lowest cold, each next from its lower neighbour, duplicates once.
    assert solve_order([16.0, 12.0, 14.0, 12.0]) == [(12.0, None), (14.0, 12.0), (16.0, 14.0)]
    assert solve_order([13.0]) == [(13.0, None)]


def test_sweep_axes_are_only_the_ones_named() -> None:
    # Without powered lengths the sweep is over the speed alone, at the configured length; a target above the
    # reachability bound is refused without a solver iteration.
    config = CatapultConfig()
    bound = reachable_speed_bound(config)
    result = sweep(config, target_speeds=[bound + 1.0], N=5, transcription="radau")
    assert result.powered_lengths == (config.track.powered_length_m,)
    (point,) = result.points
    assert point.status == INFEASIBLE_TARGET and point.iterations == 0 and point.solve_time_s == 0.0


@pytest.mark.slow  # 0.5 s: an NLP to build
def test_the_braking_bound_rejects_a_target_the_brake_cannot_stop() -> None:
    # On a 1.5 m braking section the brake's 300 N cannot stop the cart from 26 m/s after a release the motor can
    # reach (the stoppable bound, 24.7 m/s), although the motor alone could reach 28.4 m/s over the 8 m: recorded
    # unreachable with that bound, without a solver iteration.
    config = with_values(CatapultConfig(), {"track.braking_length_m": 1.5})
    assert stoppable_speed_bound(config) < 26.0 < reachable_speed_bound(config)  # the case's premise
    (point,) = sweep(config, target_speeds=[26.0], N=5, transcription="radau").points
    assert point.status == INFEASIBLE_TARGET and point.iterations == 0
    assert point.reachable_bound_mps == stoppable_speed_bound(config)


@pytest.mark.slow  # another NLP structure to build
def test_without_braking_the_motor_bound_applies() -> None:
    config = with_values(CatapultConfig(), {"track.braking_length_m": 1.5})
    (point,) = sweep(config, target_speeds=[29.0], N=5, transcription="radau", braking=False).points
    assert point.status == INFEASIBLE_TARGET and point.reachable_bound_mps == reachable_speed_bound(config)


@pytest.mark.slow
def test_the_predictor_starts_closer_than_the_neighbour() -> None:
    # The continuation predictor from the solutions at 12 and 13 m/s lands nearer the solution at 14 m/s (the
    # reference: that solve, converged) than the time-scaled 13 m/s solution alone, in the primal and the dual
    # values; with one solution it is that solution.
    problem = LaunchProblem(target_speed_mps=13.0)
    optimizer = LaunchOptimizer(problem, MultipleShooting(30))
    older = optimizer.solve(problem.replace(target_speed_mps=12.0))
    newer = optimizer.solve(problem.replace(target_speed_mps=13.0), warm_start=older)
    target = problem.replace(target_speed_mps=14.0)
    solution = optimizer.solve(target, warm_start=newer)
    assert predicted_start(optimizer, target, newer) is newer
    guess = predicted_start(optimizer, target, newer, older)
    assert guess.problem is target
    nlp, scales = optimizer.nlp, newer.raw.scales  # the predictor's scales; the reference expressed in them
    w, _, lam_g = nlp.rescaled(solution.raw.w, solution.raw.lam_x, solution.raw.lam_g, solution.raw.scales, scales)
    scaled = nlp.time_scaled(newer.raw.w, 14.0 / 13.0, scales)
    assert np.linalg.norm(guess.raw.w - w) < 0.5 * np.linalg.norm(scaled - w)
    assert np.linalg.norm(guess.raw.lam_g - lam_g) < np.linalg.norm(newer.raw.lam_g - lam_g)
    assert optimizer.solve(target, warm_start=guess).stats.iterations <= solution.stats.iterations


@pytest.mark.slow
def test_a_point_over_its_iteration_budget_stops_there() -> None:
    # With a budget of 2 iterations the warm start 4 m/s up cannot converge (the cold solve takes tens): it
    # stops at the budget, reported with its reason, and the higher target is skipped unsolved.
    config = CatapultConfig()
    result = sweep(config, target_speeds=[12.0, 16.0, 20.0], powered_lengths=[config.track.powered_length_m],
                   N=10, transcription="radau", iteration_budget=2)
    low, middle, high = result.points
    assert low.success and not low.warm_start and low.iteration_budget == 0
    assert low.peak_accel_mps2 >= low.target_speed_mps**2 / (2 * low.powered_length_m) * (1 - 1e-3)
    assert middle.status == OVER_BUDGET and not middle.success and middle.warm_start
    assert middle.iterations <= 2 and middle.iteration_budget == 2
    assert high.status == SKIPPED and high.iterations == 0
    table = result.table()
    assert "over budget" in table and "not solved within its budget of 2 iterations" in table
    with pytest.raises(ProblemError, match="iteration_budget = 0: expected an integer >= 1"):
        sweep(config, target_speeds=[12.0], iteration_budget=0)


@pytest.mark.slow
def test_diverged_multipliers_stop_the_sqp_and_mark_the_point(monkeypatch) -> None:
    # With the divergence threshold below the multipliers of the 12 m/s optimum (tens on the scaled NLP), the
    # SQP's warm start at 14 m/s is stopped at its first callback (before an iteration); the point is then likely
    # infeasible, IPOPT does not take it over, and the higher target is skipped.
    module = importlib.import_module("catapult.optimal_control.sweep")  # the package's `sweep` is the function
    monkeypatch.setattr(module, "DIVERGED_MULTIPLIER", 1e-3)
    config = CatapultConfig()
    low, middle, high = sweep(config, target_speeds=[12.0, 14.0, 16.0], N=30).points
    assert low.success and low.solver == "sqp"
    assert middle.status == LIKELY_INFEASIBLE and not middle.success and middle.solver == "sqp"
    assert middle.iterations <= 1 and middle.warm_start
    assert high.status == SKIPPED
    with pytest.raises(ProblemError, match=r"max_multiplier = 0\.0: expected a number > 0"):
        with module.progress.iteration_budget(5, max_multiplier=0.0):
            pass


@pytest.mark.slow
def test_ipopt_takes_over_a_point_the_sqp_does_not_solve_within_its_budget() -> None:
    # With a budget of 2 iterations the SQP's warm start 6 m/s up cannot converge (it takes 4-5 a point from a
    # neighbour 1 m/s away); IPOPT then takes over on the same NLP from the SQP's last iterate and solves it: the
    # point is solved, with more iterations than the budget (the two solvers' together), and its peak is at
    # least the point-mass minimum v^2 / (2 L) (an independent bound).
    config = CatapultConfig()
    result = sweep(config, target_speeds=[12.0, 18.0], powered_lengths=[config.track.powered_length_m], N=30,
                   iteration_budget=2)
    low, high = result.points
    assert low.success and high.success and high.warm_start
    assert high.iterations > 2
    assert low.solver == "sqp" and high.solver == "sqp, then ipopt"
    assert high.peak_accel_mps2 >= 18.0**2 / (2 * high.powered_length_m) * (1 - 1e-3)
