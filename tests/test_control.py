"""Tests of the launch controller (catapult.control) and the closed loop (catapult.simulate.closed_loop)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from catapult.control import LqrController, Reference, design_lqr, riccati_backward
from catapult.control.riccati import zoh_scalar
from catapult.model.parameters import CatapultConfig, ConfigError, combined_mass_properties, with_values
from catapult.simulate import InputRejected, simulate_launch
from catapult.simulate.closed_loop import Measurement, check_controller

QUIET = {"control.speed_noise_mps": 0.0, "control.position_noise_m": 0.0}


@pytest.fixture(scope="module")
def quiet_config() -> CatapultConfig:
    return with_values(CatapultConfig(), QUIET)


@pytest.fixture(scope="module")
def quiet_controller(quiet_config: CatapultConfig) -> LqrController:
    return LqrController.for_launch(quiet_config)


def test_riccati_recursion_converges_to_scipy_dare() -> None:
    # Reference: scipy.linalg.solve_discrete_are on a time-invariant slice; far from the end of a long horizon
    # the recursion's P_0 is the stabilising DARE solution (the recursion is a contraction: 1e-9 relative).
    rng = np.random.default_rng(3)
    a = np.array([[1.0, 0.01], [-0.02, 0.97]])
    b = rng.normal(size=(2, 1))
    q, r, q_n = np.diag([2.0, 0.5]), np.array([[0.3]]), np.diag([50.0, 1.0])
    n = 3000
    sol = riccati_backward(np.repeat(a[None], n, 0), np.repeat(b[None], n, 0), q, r, q_n)
    p = scipy.linalg.solve_discrete_are(a, b, q, r)
    np.testing.assert_allclose(sol.P[0], p, rtol=1e-9)
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    np.testing.assert_allclose(sol.K[0], k, rtol=1e-9)
    np.testing.assert_array_equal(sol.P[n], q_n)  # the terminal weight, exactly


def test_riccati_refuses_shapes_naming_the_argument() -> None:
    a, b = np.zeros((4, 2, 2)), np.zeros((4, 2, 1))
    with pytest.raises(ValueError, match="B has shape"):
        riccati_backward(a, np.zeros((3, 2, 1)), np.eye(2), np.eye(1), np.eye(2))
    with pytest.raises(ValueError, match="R has shape"):
        riccati_backward(a, b, np.eye(2), np.eye(2), np.eye(2))


def test_zoh_scalar_is_the_matrix_exponential() -> None:
    # Reference: scipy.linalg.expm of [[alpha, b], [0, 0]] dt, whose first row is [phi, gamma] (Van Loan).
    for alpha, b, dt in ((-3.0, 0.2, 1e-3), (-1000.0, 0.17, 1e-3), (0.5, 1.0, 0.1), (0.0, 2.0, 0.01)):
        phi, gamma = zoh_scalar(np.array([alpha]), np.array([b]), np.array([dt]))
        m = scipy.linalg.expm(np.array([[alpha, b], [0.0, 0.0]]) * dt)
        np.testing.assert_allclose([phi[0], gamma[0]], m[0], rtol=1e-12, atol=1e-15)


def test_reduced_model_thrust_gain_is_near_one_over_the_pair_mass(quiet_controller: LqrController) -> None:
    # Reference: Newton's second law along the rails, d(v)/dF = 1 / (cart + UAV mass)
    # (catapult.model.parameters.combined_mass_properties), to 6 %: the pole is the cart's centre of mass, not
    # the pair's, and the motor's line of action below it also pitches the pair, whose angular acceleration adds
    # to the pole's (on the default pair 4.9 %).
    design = quiet_controller.design
    mass = combined_mass_properties(design.reference.config).mass
    np.testing.assert_allclose(design.model.b, 1.0 / mass, rtol=0.06)
    assert np.ptp(design.model.b) < 1e-3 * np.mean(design.model.b)  # the same all along the launch
    # Drag only slows the pair: the along-track acceleration falls with the speed (a_v <= 0) once moving.
    assert np.all(design.model.a_v[1:] < 0)


def test_mid_launch_gain_is_the_stationary_lqr_gain(quiet_controller: LqrController) -> None:
    # Reference: scipy.linalg.solve_discrete_are on the slice (phi, gamma) frozen mid-launch with the same
    # weights; 0.5 s from either end of the ~1 s launch the time-varying gain has converged to the stationary
    # one of the neighbouring slices (its time constant is a few ms): 2 % (the slices drift with the speed).
    design = quiet_controller.design
    s = design.settings
    k = len(design.gain_Nspm) // 2
    a, b = np.array([[design.model.phi[k]]]), np.array([[design.model.gamma[k]]])
    q, r = np.array([[1 / s.speed_scale_mps**2]]), np.array([[1 / s.thrust_scale_N**2]])
    p = scipy.linalg.solve_discrete_are(a, b, q, r)
    stationary = float(np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)[0, 0])
    assert design.gain_Nspm[k] == pytest.approx(stationary, rel=0.02)
    assert np.all(np.isfinite(design.gain_Nspm)) and np.all(design.gain_Nspm >= 0)
    assert design.riccati.P[-1, 0, 0] == 1 / s.release_speed_scale_mps**2  # the terminal weight, exactly


def test_reference_is_sampled_at_the_period(quiet_controller: LqrController) -> None:
    ref = quiet_controller.design.reference
    np.testing.assert_allclose(np.diff(ref.t_s)[:-1], 1e-3, rtol=1e-9)
    # The end of the powered section is the release (launch.release = end_of_powered).
    assert ref.release_position_m == pytest.approx(ref.config.track.powered_length_m, abs=1e-6)


def test_design_refuses_another_period(quiet_config: CatapultConfig) -> None:
    ref = Reference.of_launch(quiet_config, period_s=2e-3)
    with pytest.raises(ValueError, match=r"control\.rate_Hz"):
        design_lqr(ref)


@pytest.mark.slow
def test_closed_loop_on_the_nominal_model_reproduces_the_open_loop(quiet_config: CatapultConfig,
                                                                  quiet_controller: LqrController) -> None:
    # Reference: the open-loop launch (cvodes, rtol 1e-8) the controller's reference is; without noise on the
    # nominal model the feedback has nothing to correct: the release speed agrees to the held-step RK4 and the
    # zero-order hold of the feedforward (1e-5 m/s), and the release happens where the open loop's does.
    open_loop = simulate_launch(quiet_config).summary
    closed = simulate_launch(quiet_config, controller=quiet_controller).summary
    assert closed["release_speed_mps"] == pytest.approx(open_loop["release_speed_mps"], abs=1e-5)
    assert abs(closed["release_speed_error_mps"]) < 1e-5
    assert closed["release_position_m"] == pytest.approx(open_loop["release_position_m"], abs=1e-6)
    assert closed["outcome"] == "stopped" and closed["uav_outcome"] == "flying"
    # The held thrust's steps (a few N from sample to sample) shake the pitch mode a little: 0.05 mm.
    assert closed["min_gap_m"] == pytest.approx(open_loop["min_gap_m"], abs=5e-5)


@pytest.mark.slow
def test_closed_loop_corrects_a_weaker_motor(quiet_config: CatapultConfig, quiet_controller: LqrController) -> None:
    # Reference: the open loop with 5 % less thrust than commanded loses about 2.5 % of the release speed
    # (v^2 proportional to the work, point-mass energy balance: 0.025 * 15.3 = 0.38 m/s); the LQR must take back
    # at least 90 % of it.
    weak = with_values(quiet_config, {"motor.force_factor": 0.95})
    profile = Reference.of_launch(quiet_config)
    from catapult.studies.controlled import _thrust_table

    table = _thrust_table(profile, None)
    open_error = simulate_launch(weak, table).summary["release_speed_mps"] - profile.release_speed_mps
    assert open_error == pytest.approx(-0.025 * profile.release_speed_mps, rel=0.15)
    closed = simulate_launch(weak, controller=quiet_controller).summary["release_speed_error_mps"]
    assert abs(closed) < 0.1 * abs(open_error)


@pytest.mark.slow
def test_commands_never_exceed_the_force_and_slew_limits() -> None:
    # Reference: the motor's limits of the configuration, motor.max_force_N and motor.max_slew_Nps * period;
    # a weak motor (force factor 0.8) makes the LQR ask for more than the limits allow.
    nominal = with_values(CatapultConfig(), {"motor.max_slew_Nps": 1500.0, "motor.max_force_N": 100.0,
                                             "control.speed_noise_mps": 0.05})
    controller = LqrController.for_launch(nominal)
    plant = with_values(nominal, {"motor.force_factor": 0.8})
    result = simulate_launch(plant, controller=controller)
    commands = result.control.command_N
    period = controller.period_s
    assert np.max(np.abs(commands)) <= 100.0 + 1e-9
    assert np.max(np.abs(np.diff(commands))) <= 1500.0 * period * (1 + 1e-12)
    assert np.max(np.abs(commands)) == pytest.approx(100.0)  # the limit was reached: saturated, not exceeded
    assert result.summary["thrust_margin_used"] == pytest.approx(1.0)
    thrust = result.attached.monitored("thrust_N")
    assert np.max(np.abs(thrust)) <= 0.8 * 100.0 + 1e-9  # delivered: the force factor times the held command


@pytest.mark.slow
def test_noise_is_seeded(quiet_config: CatapultConfig) -> None:
    # Reference: the same seed gives the same noise (numpy's Generator), another seed other commands.
    config = with_values(quiet_config, {"control.speed_noise_mps": 0.02})
    controller = LqrController.for_launch(config)
    a = simulate_launch(config, controller=controller).control.command_N
    b = simulate_launch(config, controller=controller).control.command_N
    c = simulate_launch(config, controller=controller.reseeded(7)).control.command_N
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[: len(c)], c[: len(a)])


def test_latency_delays_the_command(quiet_controller: LqrController) -> None:
    # Reference: the thrust channel just after a sample's time still carries the previous command until
    # control.latency_s (0.1 ms) has passed: the held thrust changes at t_k + latency, not at t_k.
    result = simulate_launch(with_values(CatapultConfig(), QUIET), controller=quiet_controller)
    run = result.attached.runs[0]
    switch = np.flatnonzero(np.isclose(run.t, 0.0101, atol=1e-12))
    before = np.flatnonzero(np.isclose(run.t, 0.010, atol=1e-12))
    assert switch.size == 1 and before.size == 1
    record = result.control
    k = int(np.argmin(np.abs(record.t - 0.010)))
    assert run.held_N[switch[0]] == pytest.approx(record.command_N[k - 1])  # held up to 10.1 ms: sample 9
    assert run.held_N[switch[0] + 1] == pytest.approx(record.command_N[k])  # from 10.1 ms: sample 10


@pytest.mark.parametrize(("field", "value"), [("control.rate_Hz", 0.0), ("control.latency_s", -1e-3),
                                              ("control.speed_noise_mps", -0.1), ("control.lqr_thrust_scale_N", 0.0),
                                              ("motor.force_factor", 2.0)])
def test_bad_controller_parameters_are_refused_naming_the_field(field: str, value: float) -> None:
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")) as info:
        with_values(CatapultConfig(), {field: value})
    assert info.value.field == field


def test_simulate_refuses_what_is_not_a_controller(quiet_controller: LqrController) -> None:
    with pytest.raises(InputRejected, match="SampledController") as info:
        simulate_launch(controller=object())
    assert info.value.field == "controller"
    assert check_controller(quiet_controller) is quiet_controller


def test_controller_law_is_the_documented_formula(quiet_controller: LqrController) -> None:
    # Reference: F = F_ff(s) - K(s) (v - v_ref(s)) with numpy.interp over the design's knots (an independent
    # evaluation of the compiled CasADi interpolant), then the slew clip around the previous command.
    d = quiet_controller.design
    quiet_controller.start(float(d.feedforward_N[500]))
    for s, v in ((d.position_m[500] + 1e-4, d.speed_mps[500] + 0.01), (d.position_m[500] + 2e-4, d.speed_mps[500])):
        want = np.interp(s, d.position_m, d.feedforward_N) - np.interp(s, d.position_m, d.gain_Nspm) * (
            v - np.interp(s, d.position_m, d.speed_mps))
        assert quiet_controller.law(s, v, 0.0) == pytest.approx(want, rel=1e-12, abs=1e-9)
        previous = quiet_controller._previous
        got = quiet_controller.command(Measurement(0.5, s, v, (0.01,) * 4))
        assert got == pytest.approx(min(max(want, previous - 4.0), previous + 4.0), rel=1e-12)
