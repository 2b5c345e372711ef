"""The RK4 step's dense output at its midpoint (:data:`~catapult.optimal_control.transcription.RK4_MIDPOINT_WEIGHTS`).

Expected values come from exact solutions, not from the code: the midpoint of one step of ``z' = A z`` is
``expm(A dt / 2) z0`` (scipy's matrix exponential); on the launch model, SciPy's DOP853 at a tolerance of 1e-12
(the transcription's own midpoint rows, so that the weights are checked where they are used).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from catapult.optimal_control.transcription import RK4_MIDPOINT_WEIGHTS


def _midpoint(a: np.ndarray, z0: np.ndarray, dt: float) -> np.ndarray:
    """One classical RK4 step of ``z' = a z`` and its dense output at ``dt / 2``."""
    k1 = a @ z0
    k2 = a @ (z0 + dt / 2 * k1)
    k3 = a @ (z0 + dt / 2 * k2)
    k4 = a @ (z0 + dt * k3)
    return z0 + dt * sum(b * k for b, k in zip(RK4_MIDPOINT_WEIGHTS, (k1, k2, k3, k4), strict=True))


def test_the_weights_are_the_continuous_extension_of_rk4() -> None:
    # b_i(1/2) of b_1(s) = s - 3s^2/2 + 2s^3/3, b_2 = b_3 = s^2 - 2s^3/3, b_4 = -s^2/2 + 2s^3/3 (Hairer, Norsett and
    # Wanner, Solving ODEs I, II.6): they sum to 1/2 (the midpoint of z' = 1 is exact), and the same polynomials at
    # s = 1 give RK4's weights (1, 2, 2, 1) / 6.
    s = 0.5
    middle = s**2 - 2 * s**3 / 3
    assert RK4_MIDPOINT_WEIGHTS == pytest.approx(
        (s - 1.5 * s**2 + 2 * s**3 / 3, middle, middle, -(s**2) / 2 + 2 * s**3 / 3), abs=1e-15)
    assert sum(RK4_MIDPOINT_WEIGHTS) == pytest.approx(0.5, abs=1e-15)


def test_the_midpoint_error_is_fourth_order_on_a_damped_oscillator() -> None:
    # A lightly damped 7 Hz oscillator (the pitch mode's order of magnitude) and a decaying mode: the local error of an
    # order-3 dense output is O(dt^4), so halving dt divides it by 16 (slope 4 on a log-log plot, within 0.15).
    omega = 2 * np.pi * 7.0
    a = np.array([[0.0, 1.0, 0.0], [-(omega**2), -2 * 0.05 * omega, 0.0], [0.0, 0.0, -30.0]])
    z0 = np.array([1e-3, 0.0, 2.0])
    dts = np.array([4e-3, 2e-3, 1e-3, 5e-4])
    errors = [np.linalg.norm(_midpoint(a, z0, dt) - expm(a * dt / 2) @ z0) for dt in dts]
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert slope == pytest.approx(4.0, abs=0.15)


@pytest.mark.slow  # the powered phase's interval built and a guess (about 2 s)
def test_the_transcriptions_midpoint_rows_are_fourth_order_on_the_launch_model() -> None:
    # The multiple-shooting interval's path rows at the step's middle against the same rows on the model's state
    # at dt/2 integrated by SciPy (DOP853, rtol 1e-12) from a node of the cold guess: the error falls as dt^4
    # (slope 4 within 0.3 over dt = 1, 2, 4 ms); weights applied to the wrong stages would leave an O(dt^2) error.
    import casadi as ca
    from scipy.integrate import solve_ivp

    from catapult.optimal_control import LaunchProblem, MultipleShooting, Scales
    from catapult.optimal_control.guess import initial_guess
    from catapult.optimal_control.nlp import LaunchNLP
    from catapult.optimal_control.phases import powered_phase

    problem = LaunchProblem()
    phase = powered_phase(problem.records, problem.objective_terms, problem.uniform_rail, problem.model)
    nlp = LaunchNLP(problem, MultipleShooting(N=20), compiled=False)
    scales = Scales.for_problem(problem)
    guess = nlp.unpack(initial_guess(nlp, problem, scales), scales)
    z0, w, pv = guess.powered_z[8], np.array([guess.thrust_rate[8]]), problem.parameters()
    interval, r = MultipleShooting(N=100).interval(phase), 0.01
    dts, errors = np.array([1e-3, 2e-3, 4e-3]), []
    for dt in dts:
        g = np.array([dt / r, guess.peak_accel_mps2])
        rows = np.array(interval.fn(z0, w, ca.DM(0, 1), g, pv, r)[2]).ravel()  # one RK4 step: its midpoint's rows
        exact = solve_ivp(lambda _, z: np.array(phase.rhs(z, w, pv)).ravel(), (0.0, dt / 2), z0, method="DOP853",
                          rtol=1e-12, atol=1e-14).y[:, -1]
        errors.append(np.max(np.abs(rows - np.array(phase.path(exact, g, pv)).ravel())))
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert slope == pytest.approx(4.0, abs=0.3)
