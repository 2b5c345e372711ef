"""The robust launch profile (catapult.optimal_control.robust, catapult.studies.robust, ``optimize --robust``).

References: the nominal optimum of the single-scenario NLP by two other solvers (the default SQP and IPOPT on
:class:`~catapult.optimal_control.nlp.LaunchNLP`); the variable-step simulation of the shared command in every
scenario (:func:`catapult.simulate.simulate_launch`, CVODES); an optimality argument (the robust feasible set is
inside the nominal one); the physics of a weaker levitation (a lower rest gap: the gap bound binds there first);
the Monte Carlo's own design (:func:`catapult.studies.montecarlo.design_values`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from catapult.cli.optimize import main
from catapult.contract.model import STANDARD_GRAVITY_MPS2
from catapult.errors import ExitCode
from catapult.model.parameters import with_values
from catapult.optimal_control import LaunchOptimizer, LaunchProblem, MultipleShooting, Solver
from catapult.optimal_control.constraints import ConstraintKind
from catapult.optimal_control.errors import ProblemError
from catapult.optimal_control.result import VERIFIED_TOLERANCE
from catapult.optimal_control.robust import robust_verification_config, scenario_problem, solve_robust
from catapult.studies import design_values, load_study
from catapult.studies.robust import draw_scenarios, verify_robust
from catapult.studies.uncertainty import UncertaintyError

STUDY = Path(__file__).resolve().parents[1] / "catapult" / "data" / "closed_loop_study.toml"
N = 20  # the coarsest RK4 mesh the stability check accepts (catapult.optimal_control.stability)


@pytest.fixture(scope="module")
def study():
    return load_study(STUDY)


@pytest.fixture(scope="module")
def robust3(study):
    problem = LaunchProblem(study.config, braking=False)
    return solve_robust(problem, draw_scenarios(study, 3, seed=0), transcription=MultipleShooting(N))


# -- bad input (refused before any NLP is built) ------------------------------------------------------------------

def test_fewer_than_one_scenario_is_refused_naming_the_field(study) -> None:
    for k in (0, -2, True, 2.0):
        with pytest.raises(UncertaintyError, match="scenarios") as caught:
            draw_scenarios(study, k)
        assert caught.value.field == "scenarios"
    problem = LaunchProblem(braking=False)
    with pytest.raises(ProblemError, match="K >= 1") as caught:
        solve_robust(problem, [])
    assert caught.value.field == "scenarios"


def test_the_first_scenario_must_be_the_nominal_one(study) -> None:
    problem = LaunchProblem(braking=False)
    other = with_values(problem.config, {"uav.mass_kg": 2.1})
    with pytest.raises(ProblemError, match=r"scenarios\[0\]") as caught:
        solve_robust(problem, [other, problem.config])
    assert caught.value.field == "scenarios"
    with pytest.raises(ProblemError, match=r"scenarios\[1\]"):
        solve_robust(problem, [problem.config, "uav.mass_kg"])  # type: ignore[list-item]


def test_a_stage_wise_solver_is_refused_for_the_coupled_scenarios() -> None:
    problem = LaunchProblem(braking=False)
    with pytest.raises(ProblemError, match="expected 'ipopt'") as caught:
        solve_robust(problem, [problem.config], solver=Solver("sqp"))
    assert caught.value.field == "solver"


def test_an_uncertainty_file_without_samples_is_refused_naming_the_field(tmp_path: Path) -> None:
    empty = tmp_path / "none.toml"
    empty.write_text("[requirements]\nmin_gap_m = 0.002\n")
    with pytest.raises(UncertaintyError, match=r"no \[uncertainty\] table") as caught:
        load_study(empty)
    assert caught.value.field == "uncertainty"
    blank = tmp_path / "blank.toml"
    blank.write_text("[uncertainty]\n")
    with pytest.raises(UncertaintyError, match="non-empty table") as caught:
        load_study(blank)
    assert caught.value.field == "uncertainty"


@pytest.mark.slow
def test_optimize_robust_refuses_an_uncertainty_file_without_samples(tmp_path: Path, capfd) -> None:
    empty = tmp_path / "none.toml"
    empty.write_text("[requirements]\nmin_gap_m = 0.002\n")
    assert main(["--robust", "3", "--uncertainty", str(empty), "--json"]) == ExitCode.BAD_INPUT
    reply = json.loads(capfd.readouterr().out)
    assert "[uncertainty]" in reply["error"]
    blank = tmp_path / "blank.toml"
    blank.write_text("[uncertainty]\n")
    assert main(["--robust", "3", "--uncertainty", str(blank), "--json"]) == ExitCode.BAD_INPUT
    assert "uncertainty" in json.loads(capfd.readouterr().out)["error"]


@pytest.mark.parametrize(("argv", "flag"), [
    (["--robust", "0", "--uncertainty", str(STUDY)], "--robust"),
    (["--robust", "3"], "--uncertainty"),
    (["--uncertainty", str(STUDY)], "--uncertainty"),
    (["--robust", "3", "--uncertainty", str(STUDY), "--solver", "sqp"], "--solver"),
    (["--robust", "3", "--uncertainty", str(STUDY), "--sweep", "target_speed=12:14:3"], "--sweep"),
])
def test_robust_flags_are_checked_before_any_work(argv: list[str], flag: str, capfd) -> None:
    assert main([*argv, "--json"]) == ExitCode.BAD_INPUT
    out, err = capfd.readouterr()
    assert flag in (out + err)


def test_a_risk_outside_zero_one_is_refused() -> None:
    with pytest.raises(UncertaintyError, match="risk") as caught:
        verify_robust(None, None, 10, risk=1.0)  # type: ignore[arg-type]  # refused before the study is read
    assert caught.value.field == "risk"


# -- the scenarios --------------------------------------------------------------------------------------------

@pytest.mark.slow
def test_scenarios_are_the_nominal_then_the_monte_carlo_design(study) -> None:
    scenarios = draw_scenarios(study, 4, seed=3)
    assert scenarios[0] is study.config
    design = design_values(study, 3, 3)  # the Monte Carlo's table for the same seed (catapult montecarlo)
    for config, row in zip(scenarios[1:], design, strict=True):
        for name, value in zip(study.fields, row, strict=True):
            group, key = name.split(".")
            assert getattr(getattr(config, group), key) == value


def test_a_scenario_bounds_the_command_in_its_delivered_thrust() -> None:
    problem = LaunchProblem(braking=False)
    c = problem.config
    weak = with_values(c, {"motor.force_factor": 0.9})
    lim, own = scenario_problem(problem, weak).limits(), problem.limits()
    # F = f c: the command's limits times f (exact, the product of the two numbers)
    assert lim.max_force_N == pytest.approx(0.9 * own.max_force_N, rel=1e-15)
    assert lim.max_slew_Nps == pytest.approx(0.9 * own.max_slew_Nps, rel=1e-15)
    assert scenario_problem(problem, weak).config.motor.copper_loss_WpN2 == pytest.approx(
        c.motor.copper_loss_WpN2 / 0.81, rel=1e-15)
    assert lim.max_power_W == own.max_power_W and lim.target_speed_mps == own.target_speed_mps


# -- the optimum ----------------------------------------------------------------------------------------------

@pytest.mark.slow
def test_one_nominal_scenario_reproduces_the_nominal_optimum() -> None:
    problem = LaunchProblem(braking=False)
    robust = solve_robust(problem, [problem.config], transcription=MultipleShooting(N))
    # the same NLP solved by the two single-scenario solvers: the SQP (the default) and IPOPT
    sqp = LaunchOptimizer(problem, MultipleShooting(N)).solve()
    ipopt = LaunchOptimizer(problem, MultipleShooting(N), Solver("ipopt")).solve()
    for reference in (sqp, ipopt):
        # 1e-6 relative: both solves converge to tol 1e-8 on the scaled NLP
        assert robust.objective == pytest.approx(reference.objective, rel=1e-6)
        assert robust.launches[0].peak_accel_mps2 == pytest.approx(reference.peak_accel_mps2, rel=1e-6)
        thrust = reference.profile.thrust_N
        assert np.max(np.abs(robust.command_N - thrust)) < 1e-5 * np.max(thrust)
        assert robust.end_time_s == pytest.approx(reference.release_time_s, rel=1e-6)
    price = robust.price_of_robustness
    assert price["peak_ratio"] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.slow
def test_every_scenario_flown_with_the_command_holds_its_bounds(robust3, study) -> None:
    from catapult.simulate import simulate_launch

    table = robust3.profile_table()
    assert table.uav_thrust_N is None  # every launch flies its own UAV thrust
    target = robust3.problem.target
    for config, launch in zip(robust3.scenarios, robust3.launches, strict=True):
        assert launch.release_speed_mps >= target - 1e-6  # the target as a lower bound at T_p, in the plan
        result = simulate_launch(robust_verification_config(config, target), table)
        s = result.summary
        lim = launch.problem.limits()
        assert s["released"] and s["outcome"] == "stopped"
        assert s["release_speed_mps"] == pytest.approx(target, abs=1e-6)  # released when the speed reaches it
        # by the end of the command (the scenario whose speed bound binds reaches the target at T_p, within the
        # verified tolerance: RK4 at N = 20 against CVODES) and within the powered section
        assert s["release_time_s"] <= robust3.end_time_s * (1 + VERIFIED_TOLERANCE)
        assert s["release_position_m"] <= config.track.powered_length_m
        assert s["min_gap_m"] >= lim.min_gap_m * (1 - VERIFIED_TOLERANCE)
        assert s["uav_peak_accel_g"] * STANDARD_GRAVITY_MPS2 <= lim.max_uav_accel_mps2 * (1 + VERIFIED_TOLERANCE)
        assert s["hook_peak_force_N"] <= lim.max_hook_force_N * (1 + VERIFIED_TOLERANCE)
        # the plan's speed at the release time, against the simulation's at the same time (independent method)
        speed = np.interp(s["release_time_s"], launch.profile.t_s, launch.profile.speed_mps)
        assert speed == pytest.approx(target, abs=0.02)  # RK4 at N = 20 (linear between nodes) against CVODES


@pytest.mark.slow
def test_the_robust_peak_is_not_below_the_nominal_one(robust3) -> None:
    # Every command feasible for all scenarios is feasible for the nominal one up to its release (it reaches the
    # target within the section), so neither the worst peak nor the nominal scenario's peak can be below the
    # nominal-only optimum (the robust feasible set lies inside the nominal one).
    nominal = robust3.nominal.peak_accel_mps2
    assert robust3.objective >= robust3.nominal.objective * (1 - 1e-8)
    assert robust3.nominal_peak_accel_mps2 >= nominal * (1 - 1e-8)
    assert robust3.worst_peak_accel_mps2 >= robust3.nominal_peak_accel_mps2
    price = robust3.price_of_robustness
    assert price["peak_increase_mps2"] == pytest.approx(robust3.nominal_peak_accel_mps2 - nominal, rel=1e-12)
    # the scenarios share one command: the delivered thrust of each over its force factor is the same table
    for config, launch in zip(robust3.scenarios, robust3.launches, strict=True):
        command = launch.profile.thrust_N / config.motor.force_factor
        assert np.max(np.abs(command - robust3.command_N)) < 1e-6 * np.max(robust3.command_N)
        assert launch.release_time_s == pytest.approx(robust3.end_time_s, rel=1e-9)


@pytest.mark.slow
def test_a_gap_bound_binds_in_the_weak_scenario_only() -> None:
    problem = LaunchProblem(braking=False)
    weak = with_values(problem.config, {"levitation.reference_force_N":
                                        0.9 * problem.config.levitation.reference_force_N})
    free = solve_robust(problem, [problem.config, weak], transcription=MultipleShooting(N))
    g_nominal, g_weak = free.launches[0].min_gap_m, free.launches[1].min_gap_m
    assert g_weak < g_nominal  # a weaker levitation sits lower (physics: less force at every gap)
    bound = 0.5 * (g_nominal + g_weak)
    bounded = problem.replace(min_gap_m=bound)
    result = solve_robust(bounded, [bounded.config, weak], transcription=MultipleShooting(N), nominal=free.nominal)
    weak_launch, nominal_launch = result.launches[1], result.launches[0]
    assert weak_launch.min_gap_m == pytest.approx(bound, rel=1e-6)  # at its bound ...
    assert weak_launch.active_of(ConstraintKind.GAP)
    assert not nominal_launch.active_of(ConstraintKind.GAP) and nominal_launch.min_gap_m > bound * (1 + 1e-3)
    # ... and it costs: the nominal-only optimum does not see the bound (its gap is above it), the robust one does
    assert free.nominal.min_gap_m > bound
    assert result.objective > free.objective * (1 + 1e-3)


@pytest.mark.slow
def test_verification_counts_the_launches_beyond_a_bound(robust3, study) -> None:
    from catapult.studies.statistics import wilson_interval

    check = verify_robust(robust3, study, samples=12, seed=11, workers=1)
    assert check.samples == len(check.rows) == 12
    flagged = sum(bool(r["robust_violations"]) for r in check.rows)
    assert check.violations == flagged and check.rate == flagged / 12
    assert check.interval == wilson_interval(flagged, 12)
    for row in check.rows:  # a row whose gap is below the bound is flagged, and so on (the study's own columns)
        if row["min_gap_m"] is not None and row["min_gap_m"] < robust3.problem.min_gap_m * (1 - VERIFIED_TOLERANCE):
            assert "min_gap" in row["robust_violations"]
        if not row["released"]:
            assert "release" in row["robust_violations"]
    assert check.passed == (check.rate <= check.risk)
    assert sum(check.uav_failures.values()) == sum(r["uav_outcome"] not in (None, "flying") for r in check.rows)


@pytest.mark.slow
def test_optimize_robust_json_reports_the_price_and_the_verification(tmp_path: Path, capfd) -> None:
    from catapult.model.profiles import load_profile

    code = main(["--robust", "2", "--uncertainty", str(STUDY), "-N", str(N), "--robust-samples", "3", "--json",
                 "--out", str(tmp_path)])
    reply = json.loads(capfd.readouterr().out)
    assert code == ExitCode.OK
    price = reply["robust"]["price_of_robustness"]
    assert price["nominal_only_peak_accel_mps2"] == pytest.approx(reply["nominal_only"]["peak_accel_mps2"])
    assert price["nominal_peak_accel_mps2"] >= price["nominal_only_peak_accel_mps2"] * (1 - 1e-8)
    assert reply["robust_verification"]["samples"] == 3
    table = load_profile(tmp_path / "profile.json")
    assert table.knots[-1] == pytest.approx(reply["robust"]["end_time_s"])
    assert json.loads((tmp_path / "summary.json").read_text())["robust"]["scenarios"] == 2


@pytest.mark.slow
def test_the_robust_command_has_lqr_gains_about_its_nominal_launch(robust3) -> None:
    from catapult.studies.robust import robust_lqr

    design = robust_lqr(robust3)
    assert design.gain_Nspm.size == design.position_m.size > 10
    assert np.all(design.gain_Nspm > 0)  # more thrust when slower than the reference: a stabilising sign
    # its reference is the nominal scenario flying the command (the plan's nominal copy), released at the target
    assert design.reference.release_speed_mps == pytest.approx(robust3.problem.target, abs=1e-6)
    assert np.all(np.diff(design.position_m) > 0) and design.position_m[-1] <= robust3.launches[0].release_position_m
    # the reference's thrust is the command delivered by the nominal force factor (the table, interpolated)
    t = design.reference.t_s[: design.position_m.size]
    planned = np.interp(t, robust3.command_t_s, robust3.command_N)
    np.testing.assert_allclose(design.reference.thrust_N[: t.size], planned, rtol=1e-9, atol=1e-6)


@pytest.mark.slow
def test_a_free_start_is_one_command_too() -> None:
    problem = LaunchProblem(braking=False, thrust_starts_at_zero=False)
    heavy = with_values(problem.config, {"uav.mass_kg": 2.2, "motor.force_factor": 0.97})
    result = solve_robust(problem, [problem.config, heavy], transcription=MultipleShooting(N))
    assert result.stats.success
    nominal, other = result.launches
    assert nominal.profile.thrust_N[0] > 1.0  # the start is free and used (an instant thrust is best for the peak)
    # F(0) coupled with the rates: the delivered thrust over the force factor is one command at every node
    np.testing.assert_allclose(other.profile.thrust_N / 0.97, nominal.profile.thrust_N, rtol=1e-7, atol=1e-6)


def test_a_scenario_that_cannot_reach_the_target_is_named() -> None:
    from catapult.optimal_control.errors import InfeasibleTarget

    problem = LaunchProblem(braking=False, target_speed_mps=16.0)
    # a motor limited to 60 N: the point-mass bound sqrt(2 L F / m) is below 16 m/s (catapult.model.point_mass)
    weak = with_values(problem.config, {"motor.max_force_N": 60.0})
    with pytest.raises(InfeasibleTarget, match=r"scenarios\[1\]"):
        solve_robust(problem, [problem.config, weak])
