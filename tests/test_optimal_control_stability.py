"""RK4 steps checked against the levitation's fastest mode (catapult.optimal_control.stability).

References:

* the eigenvalues of the linearised model from central finite differences of the compiled ``cart_ode`` (another
  derivative, another evaluation of the model): the fastest mode's modulus to 1e-5 relative;
* RK4's amplification factor ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`` at ``z = h lambda`` (the method's exact
  stability function): ``|R| > 1`` (a growing discrete oscillation) at N = 8, refused; ``|R| < 1`` at the N the
  message asks for (the check ignores the mode's damping, so it also refuses N = 16, where the damping keeps
  ``|R|`` just below 1 and the discrete pitch still rings far more slowly than the cart's);
* the refusal names the field and the smallest N it accepts, and that N is accepted.
"""

from __future__ import annotations

import numpy as np
import pytest

from catapult.model.equilibrium import initial_state
from catapult.model.parameters import model_vector
from catapult.optimal_control import LaunchProblem, MultipleShooting, ProblemError
from catapult.optimal_control.guess import guess_durations
from catapult.optimal_control.stability import RK4_STEP_LIMIT, check_rk4_steps, fastest_modes
from catapult.optimal_control.transcription import DirectCollocation
from catapult.runtime.functions import load


def _eigenvalues_by_differences(problem: LaunchProblem) -> np.ndarray:
    c = problem.config
    ode, p, x0 = load("cart_ode"), model_vector(c), initial_state(c)
    u = np.array([0.0, c.launch.uav_thrust_N])
    step = 1e-6
    columns = []
    for j in range(x0.size):
        dx = np.zeros_like(x0)
        dx[j] = step
        columns.append((np.array(ode(x0 + dx, u, p)).ravel() - np.array(ode(x0 - dx, u, p)).ravel()) / (2 * step))
    return np.linalg.eigvals(np.column_stack(columns))


def _rk4_growth(z: complex) -> float:
    return abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)


def test_the_fastest_mode_and_the_rk4_limit() -> None:
    problem = LaunchProblem()
    eigenvalues = _eigenvalues_by_differences(problem)
    fastest = eigenvalues[np.argmax(np.abs(eigenvalues))]
    pair, alone = fastest_modes(problem)
    assert pair == pytest.approx(abs(fastest), rel=1e-5)
    assert alone > pair  # the cart alone is lighter on the same field: its modes are faster
    powered_s, _ = guess_durations(problem)
    with pytest.raises(ProblemError, match=r"N = 16: an RK4 step of the powered phase .* use N >= (\d+)") as error:
        check_rk4_steps(problem, MultipleShooting(N=16))
    assert error.value.field == "N"
    needed = int(str(error.value).split("use N >= ")[1].split(",")[0])
    with pytest.raises(ProblemError, match="N = 8: an RK4 step"):
        check_rk4_steps(problem, MultipleShooting(N=8))
    assert _rk4_growth(powered_s / 8 * fastest) > 1.0  # refused: the discrete pitch oscillation grows
    assert _rk4_growth(powered_s / needed * fastest) < 1.0  # the N asked for is stable
    check_rk4_steps(problem, MultipleShooting(N=needed))  # and accepted
    check_rk4_steps(problem, MultipleShooting(N=needed - 1, steps=2))  # more steps per interval do as well
    check_rk4_steps(problem, DirectCollocation(N=4))  # collocation is not concerned
    assert powered_s / needed * pair <= RK4_STEP_LIMIT < powered_s / (needed - 1) * pair


def test_the_braking_phase_is_checked_with_the_cart_alone() -> None:
    problem = LaunchProblem()
    with pytest.raises(ProblemError, match="braking_intervals = 2: an RK4 step of the braking phase") as error:
        check_rk4_steps(problem, MultipleShooting(N=100, braking_intervals=2, braking_steps=1))
    assert error.value.field == "braking_intervals"
    check_rk4_steps(problem.replace(braking=False), MultipleShooting(N=100, braking_intervals=2, braking_steps=1))
