"""Tests of the shrinking-horizon MPC launch controller (catapult.control.mpc)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from catapult.control import ControlSettings, MpcController, Reference, design_mpc
from catapult.control.mpc import MEMORY_LAYOUT, QP_TOLERANCE, SETTINGS_LAYOUT, mpc_qp_function, mpc_step_function
from catapult.model.parameters import CatapultConfig, ConfigError, combined_mass_properties, with_values
from catapult.simulate import InputRejected, simulate_launch
from catapult.simulate.closed_loop import ControlRecord, Measurement
from catapult.studies.controlled import ControllerChoice, _thrust_table, prepare_control
from catapult.studies.statistics import _controller_cost

QUIET = {"control.speed_noise_mps": 0.0, "control.position_noise_m": 0.0}
PERTURBED = {"motor.force_factor": 0.97}


@pytest.fixture(scope="module")
def quiet_config() -> CatapultConfig:
    return with_values(CatapultConfig(), QUIET)


@pytest.fixture(scope="module")
def reference(quiet_config: CatapultConfig) -> Reference:
    return Reference.of_launch(quiet_config)


@pytest.fixture(scope="module")
def controller(reference: Reference) -> MpcController:
    return MpcController(design_mpc(reference))


def _step_inputs(controller: MpcController, position: float, speed: float, previous: float) -> list[np.ndarray]:
    """The step's inputs at one measurement, the memory that of a launch in progress (warm start: the reference
    thrust on the current grid)."""
    design = controller.design
    memory = design.initial_memory(previous)
    memory[MEMORY_LAYOUT.index("fresh")] = 0.0
    memory[0], memory[2] = speed, position
    memory[3] = previous
    n = design.nodes
    nodes = np.linspace(position, design.release_position_m, n + 1)[:n]
    memory[5:5 + n] = np.interp(nodes, design.knots_m, design.table[2::5])
    memory[5 + n:] = nodes
    target = np.array([design.release_position_m, design.reference.release_speed_mps])
    return [np.array([position, speed]), np.array([previous]), memory, design.knots_m, design.table, target,
            design.settings_vector]


def test_settings_layout_matches_the_design(controller: MpcController) -> None:
    s = controller.design.settings
    values = dict(zip(SETTINGS_LAYOUT, controller.design.settings_vector, strict=True))
    assert values["period_s"] == s.period_s and values["max_slew_Nps"] == s.max_slew_Nps
    assert values["observer_time_constant_s"] == s.mpc_observer_time_constant_s


@pytest.mark.slow
def test_condensed_qp_solution_is_scipy_s(controller: MpcController) -> None:
    # Reference: scipy.optimize.minimize (SLSQP, ftol 1e-14) on the same QP data (h, g, a and the bounds, from
    # mpc_qp_function); the step's plan (qrqp) must agree to 1e-5 N, the QP's solution being unique (h positive
    # definite). A mid-launch state 0.1 m/s slow, so that the release row and the slew rows matter.
    design = controller.design
    k = len(design.knots_m) // 2
    ref = design.reference
    inputs = _step_inputs(controller, float(ref.position_m[k]), float(ref.speed_mps[k]) - 0.1,
                          float(ref.thrust_N[k]))
    h, g, a, lba, uba, lbx, ubx, guess, scale = (np.array(v, dtype=float)
                                                 for v in mpc_qp_function(len(design.knots_m), design.nodes)(*inputs))
    g, lba, uba, lbx, ubx, guess, scale = (v.ravel() for v in (g, lba, uba, lbx, ubx, guess, scale))
    eq = lba == uba
    constraints = [{"type": "eq", "fun": lambda w: a[eq] @ w - lba[eq], "jac": lambda w: a[eq]},
                   {"type": "ineq", "fun": lambda w: a[~eq] @ w - lba[~eq], "jac": lambda w: a[~eq]},
                   {"type": "ineq", "fun": lambda w: uba[~eq] - a[~eq] @ w, "jac": lambda w: -a[~eq]}]
    bounds = [(lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None)
              for lo, hi in zip(lbx, ubx, strict=True)]
    start = np.clip(np.zeros_like(g), np.nan_to_num(lbx, neginf=-1e9), np.nan_to_num(ubx, posinf=1e9))
    found = scipy.optimize.minimize(lambda w: 0.5 * w @ h @ w + g @ w, start, jac=lambda w: h @ w + g,
                                    method="SLSQP", bounds=bounds, constraints=constraints,
                                    options={"ftol": 1e-14, "maxiter": 500})
    assert found.success, found.message
    plan_scipy = guess + (found.x * scale)[:design.nodes]
    out = mpc_step_function(len(design.knots_m), design.nodes)(*inputs)
    plan_step = np.array(out[1]).ravel()[5:5 + design.nodes]
    assert float(np.array(out[2])[0, 0]) <= QP_TOLERANCE  # the step's own KKT check passed
    np.testing.assert_allclose(plan_step, plan_scipy, atol=1e-5)
    # The slow pair needs more thrust than the plan: the correction is positive at the first node.
    assert plan_step[0] > guess[0]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(position=st.floats(0.0, 8.5), speed=st.floats(0.0, 25.0), previous=st.floats(-400.0, 400.0),
       seed=st.integers(0, 2**31))
def test_commands_never_exceed_the_motor(controller: MpcController, position: float, speed: float,
                                         previous: float, seed: int) -> None:
    # Reference: the motor's limits from the configuration (motor.max_force_N, motor.max_slew_Nps times the
    # period): whatever the measurement and the previous command, the command stays within them.
    s = controller.settings
    law = controller.reseeded(seed)
    previous = float(np.clip(previous, -s.max_force_N, s.max_force_N))
    law.start(previous)
    for k in range(3):
        before = law._previous
        command = law.command(Measurement(k * s.period_s, position + k * 1e-3, speed, (0.01,) * 4))
        assert abs(command) <= s.max_force_N
        assert abs(command - before) <= s.max_slew_Nps * s.period_s * (1 + 1e-12)


@pytest.mark.parametrize(("field", "value"), [("control.mpc_nodes", 1), ("control.mpc_nodes", 2.5),
                                              ("control.mpc_speed_scale_mps", 0.0),
                                              ("control.mpc_thrust_scale_N", -1.0),
                                              ("control.mpc_release_slack_scale_mps", 0.0),
                                              ("control.mpc_observer_time_constant_s", 0.0)])
def test_bad_mpc_parameters_are_refused_naming_the_field(field: str, value: float) -> None:
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        with_values(CatapultConfig(), {field: value})


def test_a_latency_longer_than_the_period_is_refused(reference: Reference) -> None:
    from dataclasses import replace

    slow = replace(ControlSettings.from_config(reference.config), latency_s=2e-3)
    with pytest.raises(InputRejected, match=r"control\.latency_s") as info:
        design_mpc(reference, slow)
    assert info.value.field == "control.latency_s"


def test_a_sample_s_control_settings_reach_its_controller(quiet_config: CatapultConfig) -> None:
    # The study's controller takes the sample's [control] table: its latency and noise, not the nominal ones.
    control = prepare_control(ControllerChoice.MPC, quiet_config, None)
    sample = with_values(quiet_config, {"control.latency_s": 5e-4, "control.speed_noise_mps": 0.02})
    law = control.controller(3, sample)
    assert law.latency_s == 5e-4 and law.settings.speed_noise_mps == 0.02
    assert law.settings.noise_seed == quiet_config.control.noise_seed + 3
    assert law.design.settings_vector[SETTINGS_LAYOUT.index("latency_s")] == 5e-4  # in the step, too
    same = control.controller(4, quiet_config)
    assert same.design is control.design  # nothing differs: the nominal design, not a new one


@pytest.mark.slow
def test_on_the_exact_model_the_mpc_reproduces_the_release_speed(quiet_config: CatapultConfig,
                                                                  controller: MpcController) -> None:
    # Reference: the nominal open-loop launch (cvodes, rtol 1e-8) whose release speed is the target; without
    # noise on the nominal model the MPC's prediction departs from it only by its 20-interval discretisation,
    # which the shrinking horizon removes as the release nears: 2e-5 m/s (measured 3e-6), no QP failure.
    closed = simulate_launch(quiet_config, controller=controller).summary
    assert abs(closed["release_speed_error_mps"]) < 2e-5
    assert closed["controller_failures"] == 0
    assert closed["outcome"] == "stopped" and closed["uav_outcome"] == "flying"
    assert closed["thrust_margin_used"] <= 1.0


@pytest.mark.slow
def test_on_a_perturbed_plant_the_mpc_hits_the_target(quiet_config: CatapultConfig, reference: Reference,
                                                      controller: MpcController) -> None:
    # Reference for the open loop: the point-mass energy balance (1/2) m v^2 = W_motor + W_rest along the rails.
    # With the motor delivering 97 % and the UAV 10 % heavier, flown on the same thrust table, the release
    # speed is sqrt(2 (0.97 W_motor + W_rest) / m'), W_motor the reference thrust's work over the track
    # (trapezoid over its samples), W_rest = (1/2) m v_ref^2 - W_motor (the UAV's thrust, drag); 15 % on the
    # miss (the drag grows with the time spent, the pitch mode takes a little).
    mass = combined_mass_properties(quiet_config).mass
    heavier = {**PERTURBED, "uav.mass_kg": quiet_config.uav.mass_kg * 1.1}
    plant = with_values(quiet_config, heavier)
    mass_plant = combined_mass_properties(plant).mass
    v_ref = reference.release_speed_mps
    work_motor = np.trapezoid(reference.thrust_N, reference.position_m)
    work_rest = 0.5 * mass * v_ref ** 2 - work_motor
    predicted = np.sqrt(2 * (0.97 * work_motor + work_rest) / mass_plant) - v_ref
    open_loop = simulate_launch(plant, _thrust_table(reference, None)).summary["release_speed_mps"] - v_ref
    assert open_loop == pytest.approx(predicted, rel=0.15)
    assert abs(open_loop) > 0.3
    closed = simulate_launch(plant, controller=controller).summary
    assert abs(closed["release_speed_error_mps"]) < 0.05
    assert closed["controller_failures"] == 0
    # The observer has learned the missing acceleration: the plant lacks about 3 % of the thrust and 10 % of
    # the UAV's inertia, a few tenths of m/s^2 (its sign: the plant is slower than the model).
    assert controller.last is not None and controller.last.disturbance_mps2 < -0.1


def test_deadline_misses_and_failures_are_counted() -> None:
    # Reference: counted by hand: of the three samples one took longer than the 1 ms period.
    record = ControlRecord(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.array([5e-4, 2e-3, 1e-3]),
                           400.0, 15.0, 1e-3, 2)
    assert record.deadline_misses == 1 and record.failures == 2 and record.max_compute_s == 2e-3
    rows = [{"controller_max_compute_s": c, "controller_deadline_misses": m, "controller_failures": f}
            for c, m, f in ((2e-4, 0, 0), (3e-3, 4, 1), (None, None, None))]
    cost = _controller_cost(rows)  # the "controller" entry of summarize's release_speed_error
    assert cost == {"max_compute_s": 3e-3, "deadline_misses": 4, "failures": 1}
