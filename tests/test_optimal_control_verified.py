"""Verified bounds: the simulated optimum against every path bound of both phases, and the refinement that makes
them hold (Verification.violations, LaunchOptimizer.solve_verified)."""

from __future__ import annotations

import numpy as np
import pytest

from catapult.optimal_control import (
    VERIFIED_TOLERANCE,
    BoundSide,
    ConstraintKind,
    DirectCollocation,
    LaunchOptimizer,
    LaunchProblem,
    PathCheck,
    PhaseName,
    ProblemError,
    RefinementAction,
    Scales,
    TranscriptionChoice,
    Verification,
)
from catapult.simulate import IntegratorKind, LaunchOutcome

H_MIN = 0.008  # the smallest gap [m]
H_MAX = 0.030  # the default largest gap [m]


def _check(kind: ConstraintKind, value: float, bound: float, side: BoundSide, phase: PhaseName,
           time_s: float = 0.1) -> PathCheck:
    # excess and relative by their definition (PathCheck's docstring): beyond the bound is positive.
    excess = value - bound if side is BoundSide.UPPER else bound - value
    return PathCheck(kind, value, bound, side, time_s, excess, excess / abs(bound), phase)


def _verification(*checks: PathCheck) -> Verification:
    return Verification(15.0, 0.0, 1.1, 0.008, LaunchOutcome.STOPPED, IntegratorKind.CVODES, checks)


def test_violations_of_a_constructed_verification() -> None:
    # Hand-made checks, their relative excess computed above from value and bound:
    low = _check(ConstraintKind.GAP, 0.00796, H_MIN, BoundSide.LOWER, PhaseName.POWERED, 0.134)  # 0.5 % beyond
    peak = _check(ConstraintKind.PEAK_ACCEL, 14.005, 14.0, BoundSide.UPPER, PhaseName.POWERED)  # 0.0357 % beyond
    high = _check(ConstraintKind.GAP, 0.0301, H_MAX, BoundSide.UPPER, PhaseName.BRAKING)  # 0.333 % beyond
    inside = _check(ConstraintKind.HOOK_FORCE, 100.0, 250.0, BoundSide.UPPER, PhaseName.POWERED)  # 60 % inside
    edge = _check(ConstraintKind.POWER, 6000.0 * (1 + 4.9e-4), 6000.0, BoundSide.UPPER, PhaseName.POWERED)
    check = _verification(low, peak, high, inside, edge)
    # Default 0.05 %: the two gaps, worst first (0.5 % then 0.333 %); the peak (0.0357 %) and the power
    # (0.049 %) are within it.
    assert VERIFIED_TOLERANCE == 5e-4
    assert check.violations() == (low, high)
    # A tighter tolerance takes the power (0.049 %) and then the peak (0.0357 %) too; a looser one nothing.
    assert check.violations(4e-4) == (low, high, edge)
    assert check.violations(1e-4) == (low, high, edge, peak)
    assert check.violations(0.0) == (low, high, edge, peak)  # every excess > 0; the hook force is inside
    assert check.violations(0.01) == ()
    # path keeps the worst check of each kind, over both phases and both bounds (the gap: the powered lower).
    assert check.path == {ConstraintKind.GAP: low, ConstraintKind.PEAK_ACCEL: peak, ConstraintKind.HOOK_FORCE: inside,
                          ConstraintKind.POWER: edge}
    assert check.worst is low
    # The one-line description: kind, value with unit (gaps in mm), bound, when, phase, % beyond.
    assert low.describe() == "gap 7.96 mm below its lower bound 8 mm at t = 0.134 s (powered phase): 0.5 % beyond"
    assert high.describe().startswith("gap 30.1 mm above its upper bound 30 mm at t = 0.1 s (braking phase): 0.333 %")
    assert inside.describe().endswith("60 % inside")
    assert low.to_dict()["unit"] == "m" and low.to_dict()["phase"] == "powered"
    for bad in (-1e-4, float("nan"), "0.05%", True):
        with pytest.raises(ProblemError, match=r"tolerance = .*: expected a finite relative tolerance >= 0"):
            check.violations(bad)


def test_nothing_checked_nothing_violated() -> None:
    check = _verification()
    assert check.violations() == () and check.worst is None and check.path == {}


@pytest.fixture(scope="module")
def coarse() -> LaunchOptimizer:
    # The case: Radau, N = 20, smallest gap 8 mm.
    return LaunchOptimizer(LaunchProblem(min_gap_m=H_MIN), TranscriptionChoice.RADAU.make(20))


@pytest.mark.slow  # a solve and a simulation at N = 20
def test_the_coarse_optimum_violates_its_gap_bound_in_simulation(coarse: LaunchOptimizer) -> None:
    result = coarse.solve()
    assert result.min_gap_m == pytest.approx(H_MIN, abs=1e-7)  # the plan holds 8 mm at its points
    check = result.verify()
    # Independently of the checks: the smallest simulated gap of the attached pair, from the verification's own
    # trajectories (CVODES, 1 ms samples); measured 7.93 mm, the collocation error between the points.
    simulated = float(check.result.attached.gaps.min())
    assert simulated < H_MIN * (1 - VERIFIED_TOLERANCE)
    assert simulated == pytest.approx(7.93e-3, abs=0.01e-3)
    gap = next(c for c in check.violations() if c.kind is ConstraintKind.GAP)
    assert (gap.side, gap.phase, gap.bound) == (BoundSide.LOWER, PhaseName.POWERED, H_MIN)
    assert gap.value == simulated and gap.relative == pytest.approx((H_MIN - simulated) / H_MIN, rel=1e-12)
    # The braking phase is checked too, against the same bounds, on the cart alone's simulated gaps.
    braking = [c for c in check.checks if c.phase is PhaseName.BRAKING]
    assert {(c.kind, c.side) for c in braking} == {(ConstraintKind.GAP, BoundSide.LOWER),
                                                   (ConstraintKind.GAP, BoundSide.UPPER)}
    lower = next(c for c in braking if c.side is BoundSide.LOWER)
    assert lower.value == float(check.result.cart.gaps.min()) and lower.time_s >= result.release_time_s
    # With no rounds allowed the refinement only verifies: the same violation, not verified.
    none = coarse.solve_verified(max_rounds=0)
    assert none.rounds == () and not none.verified and none.verification is none.initial
    assert none.violations[0].value == pytest.approx(simulated, rel=1e-9)


@pytest.mark.slow  # two solves and two simulations at N = 20
def test_refinement_makes_the_gap_bound_hold_in_simulation(coarse: LaunchOptimizer) -> None:
    reports: list[str] = []
    verified = coarse.solve_verified(on_round=lambda r: reports.append(r.describe()))
    assert verified.verified
    # The final verification's own trajectories, both phases: every gap within [8 mm, 30 mm] to 0.05 %.
    sim = verified.verification.result
    gaps = np.concatenate([sim.attached.gaps.ravel(), sim.cart.gaps.ravel()])
    assert gaps.min() >= H_MIN * (1 - VERIFIED_TOLERANCE)
    assert gaps.max() <= H_MAX * (1 + VERIFIED_TOLERANCE)
    # ... and every other path bound (checked against the declared problem, not the tightened one).
    assert all(c.relative <= VERIFIED_TOLERANCE for c in verified.verification.checks)
    assert verified.verification.path[ConstraintKind.GAP].bound == H_MIN
    # What it did: the first round tightened the smallest gap of the problem solved, by more than the simulated
    # shortfall of the first solve, and reported it.
    first = verified.rounds[0]
    assert first.action is RefinementAction.TIGHTEN and first.result.stats.warm_start
    shortfall = H_MIN - float(verified.initial.result.attached.gaps.min())
    old, new = first.changes["min_gap_m"]
    assert old == H_MIN and new - old > shortfall
    assert verified.result.problem.min_gap_m >= new and verified.declared.min_gap_m == H_MIN
    assert any(c.kind is ConstraintKind.GAP for c in first.violated)
    assert len(reports) == len(verified.rounds)
    assert reports[0].startswith("refinement round 1: violated gap 7.93")
    assert "tighten min_gap_m 0.008 -> 0.0080" in reports[0]
    after = first.to_dict()["after"]
    assert after[[c["kind"] for c in after].index("gap")]["value"] >= H_MIN * (1 - VERIFIED_TOLERANCE)


@pytest.mark.slow  # four solves up to N = 80
def test_refinement_doubles_the_mesh_when_no_bound_of_the_problem_can_move() -> None:
    # The reported peak acceleration is the optimum's own value, not a bound of the problem: exceeded in
    # simulation beyond a tight tolerance (0.02 %), only a finer mesh helps. N = 10 exceeds it by ~0.14 %;
    # the collocation error shrinks with the mesh until N = 80 holds it.
    tolerance = 2e-4
    optimizer = LaunchOptimizer(LaunchProblem(), TranscriptionChoice.RADAU.make(10))
    verified = optimizer.solve_verified(tolerance=tolerance)
    assert verified.verified and verified.rounds
    counts = [10] + [r.changes["N"][1] for r in verified.rounds]
    assert all(r.action is RefinementAction.REFINE for r in verified.rounds)
    assert counts == [10 * 2**k for k in range(len(counts))]
    assert verified.result.transcription.endswith(f"N = {counts[-1]}")
    # Independently: the final simulation's largest along-track acceleration against the final reported peak.
    sim = verified.verification.result
    peak = max(float(np.max(r.monitored("accel_track_mps2"))) for r in sim.attached.runs)
    assert peak <= verified.result.peak_accel_mps2 * (1 + tolerance)
    initial = max(float(np.max(r.monitored("accel_track_mps2"))) for r in verified.initial.result.attached.runs)
    assert initial > verified.initial.path[ConstraintKind.PEAK_ACCEL].bound * (1 + tolerance)
    # The refined solves started from the resampled coarse optimum and converged to the same release.
    assert all(not r.result.stats.warm_start and r.result.success for r in verified.rounds)
    assert verified.result.release_speed_mps == pytest.approx(15.0, abs=1e-6)


def test_bad_settings_are_refused_before_solving(coarse: LaunchOptimizer, monkeypatch: pytest.MonkeyPatch) -> None:
    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("solved before the settings were checked")

    monkeypatch.setattr(coarse, "solve", never)
    with pytest.raises(ProblemError, match=r"max_rounds = -1: expected an integer >= 0"):
        coarse.solve_verified(max_rounds=-1)
    with pytest.raises(ProblemError, match=r"tolerance = -0.001: expected a finite relative tolerance >= 0"):
        coarse.solve_verified(tolerance=-1e-3)


def test_a_refined_mesh_starts_from_the_coarse_trajectories(coarse: LaunchOptimizer) -> None:
    from catapult.optimal_control.optimizer import _resampled

    # Exact identities, no solve: resampled onto its own mesh, a decision vector is itself (every node and
    # collocation state is a sample of the interpolant); onto the doubled mesh, the old nodes are every other
    # new node, and each old interval's thrust rate and braking force hold on both its halves.
    nlp = coarse.nlp
    u = nlp.unpack(np.random.default_rng(3).uniform(0.5, 2.0, nlp.n_w),
                   Scales.for_problem(LaunchProblem(min_gap_m=H_MIN)))
    same = _resampled(u, nlp, nlp)
    for name in ("powered_z", "powered_helpers", "thrust_rate", "braking_z", "braking_helpers", "brake_force"):
        np.testing.assert_array_equal(getattr(same, name), getattr(u, name), err_msg=name)
    fine = LaunchOptimizer(LaunchProblem(min_gap_m=H_MIN), DirectCollocation(N=40, braking_intervals=2 * nlp.Nb)).nlp
    doubled = _resampled(u, fine, nlp)
    np.testing.assert_array_equal(doubled.powered_z[::2], u.powered_z)
    np.testing.assert_array_equal(doubled.braking_z[::2], u.braking_z)
    np.testing.assert_array_equal(doubled.thrust_rate, np.repeat(u.thrust_rate, 2))
    np.testing.assert_array_equal(doubled.brake_force, np.repeat(u.brake_force, 2))
    # Radau's shared nodes agree, so the solver accepts it as a start (LaunchOptimizer._start_from checks).
    np.testing.assert_array_equal(doubled.powered_z[1:], doubled.powered_helpers[:, -1])
    assert doubled.duration_s == u.duration_s and doubled.braking_duration_s == u.braking_duration_s
