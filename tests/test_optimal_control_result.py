"""Results: active set, export and simulation of the profile, warm starts, failures that keep the iterate."""

from __future__ import annotations

import numpy as np
import pytest

from catapult.model.profiles import Axis, Quantity, load_profile
from catapult.optimal_control import (
    BoundSide,
    ConstraintKind,
    LaunchOptimizer,
    LaunchProblem,
    ProblemError,
    Scales,
    Solver,
    SolverFailed,
    TranscriptionChoice,
    Unpacked,
)
from catapult.optimal_control.nlp import LaunchNLP
from catapult.simulate import simulate_launch

N = 20


@pytest.fixture(scope="module")
def optimizer() -> LaunchOptimizer:
    return LaunchOptimizer(LaunchProblem(), TranscriptionChoice.RADAU.make(N))


@pytest.fixture(scope="module")
def default(optimizer: LaunchOptimizer):
    return optimizer.solve()


@pytest.mark.slow
def test_gap_constraint_active_and_held(optimizer: LaunchOptimizer) -> None:
    # Tight smallest gap: the thrust pitches the cart nose up (motor line below the centre of mass), so the rear
    # gaps close under acceleration; at 8 mm (the unconstrained optimum dips to ~6.9 mm) they bind.
    h_min = 0.008
    result = optimizer.solve(LaunchProblem(min_gap_m=h_min))
    assert ConstraintKind.GAP in result.active_kinds
    gaps = result.active_of(ConstraintKind.GAP)
    assert all(a.side == "lower" and a.bound == pytest.approx(h_min) for a in gaps)
    # Rear containers (indices 2, 3 of cart_outputs.gaps) close first; the front ones stay well above.
    assert np.all(result.profile.gaps_m >= h_min - 1e-8)
    assert np.all(result.braking.gaps_m >= h_min - 1e-8)
    assert result.min_gap_m >= h_min - 1e-8  # every node and collocation point, both phases
    assert result.min_gap_m == pytest.approx(h_min, abs=1e-7)
    assert result.peak_accel_mps2 >= optimizer.solve().peak_accel_mps2 - 1e-9  # a constraint only costs


def test_profile_file_simulates_to_the_target(default, tmp_path) -> None:
    path = default.save_profile(tmp_path / "profile.json")
    table = load_profile(path)
    assert table.axis is Axis.TIME and table.quantity is Quantity.THRUST
    np.testing.assert_allclose(table.knots, default.profile.t_s)
    np.testing.assert_allclose(table.values, default.profile.thrust_N)
    # Independent check: CVODES (variable step, rtol 1e-8) on the exported table, released at the optimised
    # release position. Tolerance 1e-3 m/s: the collocation error of the optimiser's own integration at
    # N = 20 (h ~ 0.05 s, order 5); measured ~1e-7.
    check = default.verify()
    assert check.integrator == "cvodes" and check.outcome == "stopped"
    assert abs(check.release_speed_mismatch_mps) < 1e-3
    assert check.release_time_s == pytest.approx(default.release_time_s, abs=1e-3)
    # The file itself, as `catapult simulate --profile FILE` reads it.
    sim = simulate_launch(default.verification_config(), path)
    assert sim.summary["release_speed_mps"] == pytest.approx(check.release_speed_mps, abs=1e-9)


@pytest.mark.slow
def test_warm_start_for_a_new_target_matches_a_cold_start(optimizer: LaunchOptimizer, default) -> None:
    problem = LaunchProblem(target_speed_mps=default.problem.target + 1.0)
    warm = optimizer.solve(problem, warm_start=default)
    cold = optimizer.solve(problem)
    assert warm.stats.warm_start and not cold.stats.warm_start
    assert warm.release_speed_mps == pytest.approx(problem.target, abs=1e-6)
    # The same local optimum from both starts (IPOPT tol 1e-8 on the scaled NLP).
    assert warm.objective == pytest.approx(cold.objective, rel=1e-6)
    assert warm.stats.iterations < cold.stats.iterations


def test_a_cold_solve_from_an_optimum_stays_there(optimizer: LaunchOptimizer, default) -> None:
    # Reference: the optimum itself, a KKT point of the same NLP: started from its trajectories (primal only,
    # IPOPT's cold-start options), the solver returns to it (IPOPT tol 1e-8 on the scaled NLP).
    again = optimizer.solve(initial=optimizer.nlp.unpack(default.raw.w, default.raw.scales))
    assert not again.stats.warm_start
    assert again.objective == pytest.approx(default.objective, rel=1e-7)
    assert again.peak_accel_mps2 == pytest.approx(default.peak_accel_mps2, rel=1e-7)
    # and it did start there: fewer iterations than from the constant-acceleration guess (11 against 17)
    assert again.stats.iterations < default.stats.iterations


def test_a_bad_initial_start_is_refused_with_its_field(optimizer: LaunchOptimizer, default) -> None:
    start = optimizer.nlp.unpack(default.raw.w, default.raw.scales)
    short = Unpacked(**{**vars(start), "powered_z": start.powered_z[:-1]})
    with pytest.raises(ProblemError, match=r"initial.powered_z has shape \(20, 13\): expected \(21, 13\)"):
        optimizer.solve(initial=short)
    bad = Unpacked(**{**vars(start), "duration_s": float("nan")})
    with pytest.raises(ProblemError, match=r"initial\.duration_s = nan: expected a finite number"):
        optimizer.solve(initial=bad)
    rates = start.thrust_rate.copy()
    rates[3] = np.inf
    with pytest.raises(ProblemError, match=r"initial.thrust_rate\[3\] = inf: expected a finite number"):
        optimizer.solve(initial=Unpacked(**{**vars(start), "thrust_rate": rates}))
    with pytest.raises(ProblemError, match=r"initial\.peak_accel_mps2 = '14': expected a finite number"):
        optimizer.solve(initial=Unpacked(**{**vars(start), "peak_accel_mps2": "14"}))
    # Radau's shared nodes: a node state that is not the last collocation state before it
    nodes = start.powered_z.copy()
    nodes[5, 0] += 0.01
    with pytest.raises(ProblemError, match=r"initial.powered_z\[5\] and initial.powered_helpers\[4, -1\] differ"):
        optimizer.solve(initial=Unpacked(**{**vars(start), "powered_z": nodes}))
    with pytest.raises(ProblemError, match="warm_start or from initial, not both"):
        optimizer.solve(warm_start=default, initial=start)
    with pytest.raises(ProblemError, match="initial = ndarray: expected an Unpacked"):
        optimizer.solve(initial=default.raw.w)


def test_initial_without_braking_takes_any_empty_braking_arrays() -> None:
    # Without a braking phase its arrays are empty: any empty array will do (np.zeros(0) as well as (0, 12)).
    optimizer = LaunchOptimizer(LaunchProblem(braking=False), TranscriptionChoice.RADAU.make(10))
    scales = Scales.for_problem(optimizer.problem)
    start = optimizer.nlp.unpack(np.ones(optimizer.nlp.n_w), scales)
    empty = Unpacked(**{**vars(start), "braking_z": np.zeros(0), "brake_force": [], "braking_helpers": np.zeros(0)})
    np.testing.assert_array_equal(optimizer._start_from(empty, scales), optimizer.nlp.pack(start, scales))


@pytest.mark.slow  # six solves
def test_a_warm_start_is_time_scaled_only_towards_a_higher_target(optimizer: LaunchOptimizer, default,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    # Going down, the optimum itself is the better start (measured: fewer iterations in every case; see
    # LaunchOptimizer.solve); the reference for the result is a cold solve of the same problem.
    scaled: list[float] = []
    original = optimizer.nlp.time_scaled
    monkeypatch.setattr(optimizer.nlp, "time_scaled",
                        lambda w, factor, scales: scaled.append(factor) or original(w, factor, scales))
    lower = LaunchProblem(target_speed_mps=default.problem.target - 0.5)
    warm = optimizer.solve(lower, warm_start=default)
    assert scaled == []
    assert warm.objective == pytest.approx(optimizer.solve(lower).objective, rel=1e-6)
    optimizer.solve(LaunchProblem(target_speed_mps=default.problem.target + 0.5), warm_start=default)
    assert scaled == [pytest.approx((default.problem.target + 0.5) / default.problem.target)]


def test_solver_failure_raises_with_status_and_iterate() -> None:
    optimizer = LaunchOptimizer(LaunchProblem(), TranscriptionChoice.RADAU.make(10), Solver(max_iterations=3))
    with pytest.raises(SolverFailed) as info:
        optimizer.solve()
    assert info.value.status == "Maximum_Iterations_Exceeded"
    assert "Maximum_Iterations_Exceeded" in str(info.value)
    iterate = info.value.iterate
    assert not iterate.success and iterate.stats.iterations == 3
    assert iterate.profile.t_s.shape == (11,) and np.all(np.isfinite(iterate.profile.thrust_N))


def test_summary_has_the_documented_keys(optimizer: LaunchOptimizer, default) -> None:
    summary = default.summary()
    for key in ("status", "objective", "release_speed_mps", "release_time_s", "release_position_m",
                "peak_accel_mps2", "min_gap_m", "setup_time_s", "solve_time_s", "iterations"):
        assert key in summary
    assert summary["status"] == "Solve_Succeeded" and summary["iterations"] > 0
    # The set-up is reported once, by the first solve of an optimizer (here possibly another test's).
    assert optimizer.setup_time_s > 0 and summary["setup_time_s"] in (0.0, optimizer.setup_time_s)
    assert summary["solve_time_s"] > 0
    assert set(summary["active"]) <= {k.value for k in ConstraintKind}


# -- path constraints between the nodes ------------------------------------------------------------------------


@pytest.mark.slow  # 0.5-2 s: default suite budget
@pytest.mark.parametrize("choice", [TranscriptionChoice.RADAU, TranscriptionChoice.LEGENDRE,
                                    TranscriptionChoice.MULTIPLE_SHOOTING])
def test_every_path_constraint_holds_at_the_interior_points(choice: TranscriptionChoice) -> None:
    # Counting rows (the layout, not the solver): every path kind of the powered phase, the peak-acceleration
    # epigraph included, has one row per node (N + 1, the release node too) and per interior point of every
    # interval (Radau 3 collocation points of which the last is the next node: 2; Legendre 3; RK4 with one
    # step: its midpoint, 1).
    interior = {TranscriptionChoice.RADAU: 2, TranscriptionChoice.LEGENDRE: 3,
                TranscriptionChoice.MULTIPLE_SHOOTING: 1}[choice]
    nlp = LaunchNLP(LaunchProblem(), choice.make(6))  # the rows only: no solver (RK4 at N = 6 is refused)
    for kind in (ConstraintKind.PEAK_ACCEL, ConstraintKind.HOOK_FORCE, ConstraintKind.UAV_ACCEL, ConstraintKind.POWER):
        rows = (nlp.row_kind == kind) & (nlp.row_phase == "powered")
        assert int(rows.sum()) == 6 * (1 + interior) + 1, (choice, kind)
        assert int(((nlp.row_point > 0) & rows).sum()) == 6 * interior


def test_reported_peak_is_the_largest_over_every_constrained_point(default) -> None:
    # The peak is a_peak plus the largest epigraph row (a - a_peak): over nodes and collocation points, so at
    # least the largest node value, and at the optimum it is the epigraph slack itself (weight positive).
    u = default.raw.w
    nlp = LaunchOptimizer(LaunchProblem(), TranscriptionChoice.RADAU.make(N)).nlp
    slack = nlp.unpack(u, default.raw.scales).peak_accel_mps2
    assert default.peak_accel_mps2 >= float(np.max(default.profile.accel_mps2))
    assert default.peak_accel_mps2 == pytest.approx(slack, abs=1e-6)


@pytest.mark.slow
def test_resimulated_launch_stays_within_the_reported_bounds() -> None:
    # Reference: CVODES (variable step, rtol 1e-8) on the exported thrust table, sampled every 1 ms
    # (OptimalLaunch.verify). The case: the default optimum for 15 m/s (Radau, N = 50) peaked at
    # 14.087 m/s^2 in re-simulation against 14.063 reported (+0.17 %) while the epigraph held at the nodes
    # only; with it at every collocation point the re-simulated peak, and every other path constraint, stays
    # within 0.05 % of the reported bound (measured +0.03 %). The rest is the collocation's discretisation
    # error, which verify() reports.
    result = LaunchOptimizer(LaunchProblem(target_speed_mps=15.0), TranscriptionChoice.RADAU.make(50)).solve()
    check = result.verify()
    # every path record whose expression is a function of the state is checked (the thrust's both bounds too)
    assert set(check.path) == {ConstraintKind.GAP, ConstraintKind.UAV_ACCEL, ConstraintKind.HOOK_FORCE,
                               ConstraintKind.POWER, ConstraintKind.MAX_FORCE, ConstraintKind.MIN_FORCE,
                               ConstraintKind.PEAK_ACCEL}
    for kind, item in check.path.items():
        assert item.relative <= 5e-4, (kind, item)
    assert check.violations() == ()  # the same, at the default tolerance, over both phases' checks
    peak = check.path[ConstraintKind.PEAK_ACCEL]
    # The check's numbers are the simulation's own: its largest along-track acceleration in the powered phase.
    assert peak.value == pytest.approx(max(np.max(r.monitored("accel_track_mps2"))
                                           for r in check.result.attached.runs), rel=1e-15)
    assert check.worst is max(check.path.values(), key=lambda c: c.relative)


@pytest.mark.slow
def test_resimulated_gap_stays_within_an_active_bound() -> None:
    # As above with the smallest gap bound active (8 mm, the rear containers bind): re-simulated, the gap
    # stays within 0.05 % of it (measured 7.9964 mm, -0.045 %).
    result = LaunchOptimizer(LaunchProblem(min_gap_m=0.008), TranscriptionChoice.RADAU.make(50)).solve()
    assert ConstraintKind.GAP in result.active_kinds
    check = result.verify()
    gap = check.path[ConstraintKind.GAP]
    assert gap.side is BoundSide.LOWER and gap.bound == 0.008
    assert gap.relative <= 5e-4
    assert check.worst.relative <= 5e-4


@pytest.mark.slow
def test_an_inclined_launch_starts_at_rest_under_the_holding_thrust() -> None:
    # On a 5 deg base the motor holds the pair at rest before the launch: F(0) is the rest state's holding
    # thrust, (m_cart + m_uav) g sin(5 deg) by statics (formerly F(0) = 0, and the cart rolled back at t = 0),
    # and the first node's along-track acceleration is zero (the UAV's propeller off, as in the rest state).
    import math

    from catapult.model.parameters import CatapultConfig, with_values

    config = with_values(CatapultConfig(), {"track.base_inclination_rad": math.radians(5.0),
                                            "launch.uav_thrust_N": 0.0})
    result = LaunchOptimizer(LaunchProblem(config), TranscriptionChoice.RADAU.make(N)).solve()
    weight = (config.cart.mass_kg + config.uav.mass_kg) * config.environment.gravity_mps2
    assert result.profile.thrust_N[0] == pytest.approx(weight * math.sin(math.radians(5.0)), abs=1e-9)
    assert result.profile.accel_mps2[0] == pytest.approx(0.0, abs=1e-9)
    assert result.release_speed_mps == pytest.approx(result.problem.target, abs=1e-6)
