"""Constraint records and objective terms (catapult.optimal_control.constraints), the built-in ones and a user's.

References:

* every built-in record binds: for each, a problem whose optimum without the record's limit (or with the
  default one) lies beyond a tightened limit, read from the optimum's own profile (the report functions, not
  the constraint rows), and whose constrained optimum holds the limit to the solver's tolerance and reports the
  record active (item 6 of the issue "The optimiser rebuilt");
* a user's pitch limit: the unconstrained optimum's pitch exceeds it, the constrained optimum holds it at every
  node (IPOPT's bound relaxation, 1e-8 relative, is the tolerance), with IPOPT, fatrop and the SQP; verify()
  checks the simulated pitch, whose largest value is read here from the simulation's own states;
* a user's objective term: optimality alone orders the two optima (``J0(x1) >= J0(x0)`` and
  ``J0(x1) + w J1(x1) <= J0(x0) + w J1(x0)``, so ``J1(x1) <= J1(x0)``), and the term's integral agrees with the
  trapezoidal rule on the re-simulated gap rates (the simulator's own channels) to 10 %;
* bad input: errors name the field and the value.

The solves run on CasADi's virtual machine (``CATAPULT_COMPILE_NLP=0``, tests/conftest.py) at N = 20.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from catapult.model.parameters import CatapultConfig, with_values
from catapult.optimal_control import (
    LaunchOptimizer,
    LaunchProblem,
    MultipleShooting,
    Objective,
    PhaseName,
    ProblemError,
    Scales,
    Solver,
    SolverChoice,
    TranscriptionChoice,
)
from catapult.optimal_control.constraints import (
    BUILTIN_CONSTRAINTS,
    EndConstraint,
    ObjectiveTerm,
    PathConstraint,
    Where,
)
from catapult.optimal_control.phases import signal_names
from catapult.optimal_control.problem import Limits, configured

N = 20
PITCH_LIMIT_RAD = 0.01
MIN_TIME = {Objective.TIME: 1.0, Objective.JERK: 1e-3}


def _pitch(limit: float = PITCH_LIMIT_RAD) -> PathConstraint:
    return PathConstraint("pitch", lambda s: s["theta"], upper=limit, phase="powered", unit="rad")


def _solve(problem: LaunchProblem, transcription=None, solver=None, **options):
    transcription = TranscriptionChoice.RADAU.make(N) if transcription is None else transcription
    return LaunchOptimizer(problem, transcription, solver).solve(**options)


# -- bad input (no solve) ---------------------------------------------------------------------------------------


def test_an_unknown_signal_is_named_with_the_signals_there_are() -> None:
    with pytest.raises(ProblemError, match=r"constraint 'pitch'.*unknown signal 'pitch_rad'.*theta") as err:
        LaunchProblem().subject_to(PathConstraint("pitch", lambda s: s["pitch_rad"], upper=0.01))
    assert err.value.field == "expression"
    with pytest.raises(ProblemError, match=r"objective term 'rate'.*unknown signal 'gap_rate'") as err:
        LaunchProblem().add_objective(ObjectiveTerm("rate", lambda s: s["gap_rate"]))
    assert err.value.field == "expression"


@pytest.mark.parametrize(("options", "field", "value"), [
    ({"lower": 0.02, "upper": 0.01}, "upper", "0.01"),
    ({"upper": "max_pitch_rad"}, "upper", "max_pitch_rad"),
    ({"lower": math.nan}, "lower", "nan"),
    ({"upper": True}, "upper", "True"),
    ({}, "upper", "None"),
    ({"upper": 0.01, "phase": "coasting"}, "phase", "coasting"),
    ({"upper": 0.01, "where": "sometimes"}, "where", "sometimes"),
    ({"upper": 0.01, "scale": 0.0}, "scale", "0.0"),
    ({"upper": 0.01, "scale": -1.0}, "scale", "-1.0"),
])
def test_bad_bounds_phase_and_scale_name_the_field_and_value(options: dict, field: str, value: str) -> None:
    with pytest.raises(ProblemError, match=value) as err:
        PathConstraint("pitch", lambda s: s["theta"], **options)
    assert err.value.field == field


def test_bad_records_and_terms_are_refused_with_their_name() -> None:
    with pytest.raises(ProblemError, match="name") as err:
        PathConstraint("", lambda s: s["theta"], upper=0.01)
    assert err.value.field == "name"
    with pytest.raises(ProblemError, match=r"'gap'.*taken") as err:  # a built-in record's name
        LaunchProblem().subject_to(PathConstraint("gap", lambda s: s["theta"], upper=0.01))
    assert err.value.field == "name"
    with pytest.raises(ProblemError, match="braking") as err:  # a braking record without a braking phase
        LaunchProblem(braking=False).subject_to(PathConstraint("pitch", lambda s: s["theta"], upper=0.01,
                                                               phase="braking"))
    assert err.value.field == "phase"
    with pytest.raises(ProblemError, match="one decision variable") as err:  # a control inside an expression
        LaunchProblem().subject_to(PathConstraint("rate", lambda s: 2 * s["thrust_rate_Nps"], upper=10.0))
    assert err.value.field == "expression"
    with pytest.raises(ProblemError, match="constant") as err:
        LaunchProblem().subject_to(PathConstraint("one", lambda s: 1.0, upper=2.0))
    assert err.value.field == "expression"
    with pytest.raises(ProblemError, match="weight = -1") as err:
        ObjectiveTerm("rate", lambda s: s["theta"] ** 2, weight=-1.0)
    assert err.value.field == "weight"
    with pytest.raises(ProblemError, match="scalar") as err:  # four gap rates: not one integrand
        LaunchProblem().add_objective(ObjectiveTerm("rates", lambda s: s["gap_rates_mps"]))
    assert err.value.field == "integrand"
    with pytest.raises(ProblemError, match="constraints") as err:
        LaunchProblem(constraints=("pitch",))
    assert err.value.field == "constraints"


def test_subject_to_returns_a_new_problem() -> None:
    base = LaunchProblem()
    limited = base.subject_to(_pitch())
    assert base.constraints == () and limited.constraints == (_pitch_record := limited.constraints[0],)
    assert _pitch_record.name == "pitch" and _pitch_record.where is Where.PATH
    assert limited.records == (*BUILTIN_CONSTRAINTS, _pitch_record)
    assert limited.replace(target_speed_mps=16.0).structure == limited.structure  # the same NLP re-solves it
    assert base.structure != limited.structure


def test_builtin_records_are_named_by_their_kind_and_read_known_signals() -> None:
    for record in BUILTIN_CONSTRAINTS:
        assert record.name == record.kind.value
    names = {(r.phase, r.name) for r in BUILTIN_CONSTRAINTS}
    assert len(names) == len(BUILTIN_CONSTRAINTS)  # one record each
    assert {"theta", "thrust_N", "gaps_m", "gap_rates_mps", "peak_accel_mps2"} <= set(signal_names("powered"))
    assert "thrust_N" not in signal_names("braking") and "brake_force_N" in signal_names("braking")


def test_bounds_come_from_the_limits() -> None:
    # Each record's bounds are the configuration's numbers (the schema's values, read here from the config).
    config = with_values(CatapultConfig(), {"motor.max_power_W": 4321.0, "uav.max_hook_force_N": 77.0})
    lim = LaunchProblem(config, min_gap_m=0.004, speed_tolerance_mps=0.25).limits()
    by_name = {(r.phase, r.name): r for r in BUILTIN_CONSTRAINTS}
    assert by_name[(PhaseName.POWERED, "power")].bounds(lim) == (-math.inf, 4321.0)
    assert by_name[(PhaseName.POWERED, "hook_force")].bounds(lim) == (-math.inf, 77.0 ** 2)
    assert by_name[(PhaseName.BRAKING, "gap")].bounds(lim) == (0.004, 0.030)
    assert by_name[(PhaseName.POWERED, "release_speed")].bounds(lim) == (15.0 - 0.25, 15.0 + 0.25)
    assert by_name[(PhaseName.POWERED, "slew")].bounds(lim) == (-config.motor.max_slew_Nps, config.motor.max_slew_Nps)
    assert by_name[(PhaseName.BRAKING, "stop_position")].bounds(lim) == (
        -math.inf, config.track.powered_length_m + config.track.braking_length_m)


@pytest.mark.slow  # builds an NLP (about 1 s)
def test_a_user_record_is_rows_of_the_nlp_with_its_bounds_and_scale() -> None:
    # Radau N = 4, degree 3: the pitch holds at the N + 1 nodes and at the 2 interior collocation points of each
    # interval (the third is the next node): 4 * 3 + 1 rows, each bounded by upper / scale.
    record = PathConstraint("pitch", lambda s: s["theta"], upper=0.02, scale=0.01)
    problem = LaunchProblem().subject_to(record)
    nlp = LaunchOptimizer(problem, TranscriptionChoice.RADAU.make(4)).nlp
    rows = np.flatnonzero([r is record for r in nlp.row_record])
    assert rows.size == 4 * 3 + 1
    _, _, lbg, ubg = nlp.bounds(problem)
    assert np.all(ubg[rows] == 0.02 / 0.01) and np.all(lbg[rows] == -np.inf)
    assert np.all(nlp.row_scales(Scales.for_problem(problem))[rows] == 0.01)
    with pytest.raises(ValueError, match="constraints"):  # the NLP is not for a problem without the record
        nlp.bounds(LaunchProblem())


# -- a user's pitch limit ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def default():
    return _solve(LaunchProblem())


@pytest.mark.slow
def test_a_user_pitch_limit_binds_and_is_verified(default) -> None:
    assert float(np.max(default.profile.pitch_rad)) > PITCH_LIMIT_RAD * 1.1  # the free optimum violates it
    result = _solve(LaunchProblem().subject_to(_pitch()))
    assert float(np.max(result.profile.pitch_rad)) <= PITCH_LIMIT_RAD * (1 + 1e-6)
    active = [a for a in result.active if a.name == "pitch"]
    assert active and all(a.kind.value == "user" and a.phase is PhaseName.POWERED for a in active)
    assert all(a.bound == pytest.approx(PITCH_LIMIT_RAD, rel=1e-12) for a in active)
    assert "pitch" in result.summary()["active"]
    # holding the pitch down costs peak acceleration (the default optimum is the least peak without it)
    assert result.peak_accel_mps2 >= default.peak_accel_mps2 - 1e-6
    check = result.verify()
    pitch = check.by_name["pitch"]
    theta = check.result.attached["theta_rad"]  # the simulation's own pitch, up to the release
    assert pitch.phase is PhaseName.POWERED and pitch.bound == PITCH_LIMIT_RAD and pitch.unit == "rad"
    assert pitch.value == pytest.approx(float(np.max(theta)), rel=1e-12)
    assert pitch.relative == pytest.approx((float(np.max(theta)) - PITCH_LIMIT_RAD) / PITCH_LIMIT_RAD, rel=1e-9)
    assert pitch.relative < 0.05  # the simulated pitch stays near the bound (N = 20: discretisation error)


@pytest.mark.slow
@pytest.mark.parametrize("choice", [SolverChoice.SQP, SolverChoice.FATROP])
def test_the_pitch_limit_through_the_structured_solvers(choice: SolverChoice) -> None:
    # The SQP on multiple shooting (its rows stay stage-wise: the pitch rows of a node are its stage's) and
    # fatrop on Radau collocation take the user's record like the built-in ones; IPOPT on the same NLP agrees.
    transcription = MultipleShooting(N=N) if choice is SolverChoice.SQP else TranscriptionChoice.RADAU.make(N)
    problem = LaunchProblem().subject_to(_pitch())
    result = _solve(problem, transcription, Solver(choice=choice))
    assert result.success
    assert float(np.max(result.profile.pitch_rad)) <= PITCH_LIMIT_RAD * (1 + 1e-6)
    assert "pitch" in {a.name for a in result.active}
    reference = _solve(problem, transcription)
    # the SQP's dual tolerance leaves 1.3e-6 relative on the peak (measured), fatrop's 1e-9
    assert result.peak_accel_mps2 == pytest.approx(reference.peak_accel_mps2, rel=1e-5)


@pytest.mark.slow
def test_an_end_constraint_on_the_release_pitch_rate(default) -> None:
    # EndConstraint: at the release only. The free optimum releases with a pitch rate Q; bound it to a third of
    # that (same sign) and the constrained optimum releases at the bound, reported as a terminal row (point -1).
    q_free = float(default.profile.state[-1, 10])  # Q, the pitch rate [rad/s]
    bound = q_free / 3
    record = EndConstraint("release_pitch_rate", lambda s: s["Q"], **({"upper": bound} if q_free > 0 else
                                                                       {"lower": bound}))
    result = _solve(LaunchProblem().subject_to(record))
    assert float(result.profile.state[-1, 10]) == pytest.approx(bound, abs=1e-7)
    active = [a for a in result.active if a.name == "release_pitch_rate"]
    assert len(active) == 1 and active[0].point == -1


# -- a user's objective term ------------------------------------------------------------------------------------


def _gap_rate(weight: float) -> ObjectiveTerm:
    return ObjectiveTerm("gap_rate", lambda s: ca.sumsqr(s["gap_rates_mps"]), weight=weight, unit="m^2/s")


@pytest.mark.slow
def test_a_gap_rate_penalty_moves_the_optimum_as_predicted() -> None:
    free = _solve(LaunchProblem().add_objective(_gap_rate(0.0)))
    damped = _solve(LaunchProblem().add_objective(_gap_rate(100.0)))
    j1_free, j1_damped = free.user_terms["gap_rate"], damped.user_terms["gap_rate"]
    # optimality orders them: less gap rate, no less peak (the peak alone is least at the free optimum)
    assert j1_damped < j1_free
    assert damped.peak_accel_mps2 >= free.peak_accel_mps2 - 1e-8
    assert damped.objective == pytest.approx(damped.terms[Objective.PEAK_ACCELERATION]
                                             + 1e-3 * damped.terms[Objective.JERK] + 100.0 * j1_damped, rel=1e-9)
    assert damped.objective <= free.objective + 100.0 * j1_free
    # the integral itself: the trapezoidal rule on the simulation's own gap-rate channels (CVODES, 1 ms samples)
    attached = free.verify().result.attached
    rates = np.column_stack([attached[f"gap_rate_{c}_mps"]
                             for c in ("front_left", "front_right", "rear_left", "rear_right")])
    # measured 5.4 % apart at N = 20: the discretisation error of a rate of the heave oscillation
    assert j1_free == pytest.approx(float(np.trapezoid(np.sum(rates**2, axis=1), attached.t)), rel=0.1)


# -- every built-in record binds --------------------------------------------------------------------------------


def _config(**values: float) -> CatapultConfig:
    return with_values(CatapultConfig(), {k.replace("__", "."): v for k, v in values.items()})


@pytest.fixture(scope="module")
def min_time():
    return _solve(LaunchProblem(objective=MIN_TIME))


@pytest.mark.slow
@pytest.mark.parametrize(("name", "phase", "make", "limit", "free_value", "value"), [
    # name, phase, the problem with the limit, the limit, the free optimum's value, the constrained one's
    ("uav_accel", "powered", lambda: LaunchProblem(_config(uav__max_longitudinal_accel_g=3.0), objective=MIN_TIME),
     3.0 * 9.80665, lambda r: np.max(r.profile.uav_accel_mps2), lambda r: np.max(r.profile.uav_accel_mps2)),
    ("hook_force", "powered", lambda: LaunchProblem(_config(uav__max_hook_force_N=60.0), objective=MIN_TIME),
     60.0, lambda r: np.max(r.profile.hook_force_N), lambda r: np.max(r.profile.hook_force_N)),
    ("power", "powered", lambda: LaunchProblem(_config(motor__max_power_W=2500.0), objective=MIN_TIME),
     2500.0, lambda r: np.max(r.profile.power_W), lambda r: np.max(r.profile.power_W)),
    ("max_force", "powered", lambda: LaunchProblem(_config(motor__max_force_N=150.0), objective=MIN_TIME),
     150.0, lambda r: np.max(r.profile.thrust_N), lambda r: np.max(r.profile.thrust_N)),
    ("slew", "powered", lambda: LaunchProblem(_config(motor__max_slew_Nps=3000.0), objective=MIN_TIME),
     3000.0, lambda r: np.max(np.abs(r.profile.thrust_rate_Nps)), lambda r: np.max(np.abs(r.profile.thrust_rate_Nps))),
    ("gap", "powered", lambda: LaunchProblem(min_gap_m=0.0075),
     -0.0075, lambda r: -np.min(r.profile.gaps_m), lambda r: -np.min(r.profile.gaps_m)),
    ("gap", "braking", lambda: LaunchProblem(max_gap_m=0.0175),
     0.0175, lambda r: np.max(r.braking.gaps_m), lambda r: np.max(r.braking.gaps_m)),
    ("max_brake", "braking", lambda: LaunchProblem(_config(motor__max_brake_force_N=165.0,
                                                           launch__brake_force_N=150.0, track__braking_length_m=2.8)),
     165.0, None, lambda r: np.max(r.braking.brake_force_N)),
    ("stop_position", "braking", lambda: LaunchProblem(_config(track__braking_length_m=2.8)),
     10.8, lambda r: r.stop_position_m, lambda r: r.stop_position_m),
])
def test_every_builtin_record_binds(name, phase, make, limit, free_value, value, default, min_time) -> None:
    problem = make()
    free = min_time if problem.objective == MIN_TIME else default
    if free_value is not None:  # the free optimum (the default limit) is beyond the tightened one
        assert float(free_value(free)) > limit + 1e-3 * abs(limit)
    result = _solve(problem, active_tolerance=1e-3)
    held = float(value(result))
    assert held <= limit + 1e-6 * abs(limit)
    assert held == pytest.approx(limit, rel=1e-3)  # at the bound
    assert (PhaseName(phase), name) in {(a.phase, a.name) for a in result.active}


@pytest.mark.slow
def test_the_default_records_that_bind_at_the_default_optimum(default) -> None:
    # The peak epigraph, the release and the stop conditions bind at every optimum of the default problem: the
    # peak is the slack, the release speed the target, the release at the powered section's end (8 m), the cart
    # stopped.
    active = {(a.phase.value, a.name) for a in default.active}
    assert {("powered", "peak_accel"), ("powered", "release_speed"), ("powered", "release_position"),
            ("braking", "stop_speed")} <= active
    assert default.release_speed_mps == pytest.approx(15.0, abs=1e-7)
    assert default.release_position_m == pytest.approx(8.0, abs=1e-6)
    assert float(default.braking.speed_mps[-1]) == pytest.approx(0.0, abs=1e-7)


@pytest.mark.slow
def test_the_thrust_lower_bound_binds_below_the_uav_own_speed() -> None:
    # 4 m/s is below what the UAV's own 8 N thrust reaches over the section: the motor pushes nothing (F = 0).
    result = _solve(LaunchProblem(target_speed_mps=4.0))
    assert float(np.max(np.abs(result.profile.thrust_N))) < 1e-3
    assert ("min_force" in {a.name for a in result.active})


@pytest.mark.slow
def test_the_release_at_the_end_binds_the_release_position(min_time) -> None:
    # The quickest launch reaches the target well before the end of the powered section (about v^2 / 2 a with
    # the UAV's 4 g limit: 2.9 m of 8); released at the end (ReleasePosition.AT_END: lower = upper = 8 m), it
    # must travel the whole section, and the release position row is active as an equality.
    assert min_time.release_position_m < 0.5 * 8.0
    result = _solve(LaunchProblem(objective=MIN_TIME, release="at_end"))
    assert result.release_position_m == pytest.approx(8.0, abs=1e-6)
    active = [a for a in result.active if a.name == "release_position"]
    assert len(active) == 1 and active[0].side.value == "equality" and active[0].bound == pytest.approx(8.0)


def test_limits_and_problem_vector_read_the_configuration_by_name() -> None:
    # Each configured limit names a field of the validated schema, and reads that field's value; each entry of
    # the NLP parameter vector that names a schema field holds that field's value (the config read directly).
    from catapult.contract import schema
    from catapult.optimal_control.layouts import PROBLEM_VECTOR

    config = with_values(CatapultConfig(), {"motor.max_slew_Nps": 3210.0, "motor.copper_loss_WpN2": 0.02})
    problem = LaunchProblem(config)
    lim = problem.limits()
    for name, source in Limits.from_config().items():
        group, _, key = source.partition(".")
        assert schema.param(source) is not None
        assert getattr(lim, name) == getattr(getattr(config, group), key)
    assert lim.max_slew_Nps == 3210.0
    vector = PROBLEM_VECTOR.unpack(problem.parameters())
    assert float(vector["motor.copper_loss_WpN2"]) == 0.02
    assert float(vector["launch.uav_thrust_N"]) == config.launch.uav_thrust_N
    with pytest.raises(ProblemError, match=r"motor\.no_such_field"):
        configured(config, "motor.no_such_field")
