"""The optimiser on the two-body model (``LaunchProblem(model="two-body")``, ``catapult optimize --model two-body``).

References, none of them the code under test:

* the rigid model's optimum, which the two-body optimum must approach as the hook's stiffness ``k`` grows with
  the error falling as ``1/k`` (the quasi-static deflection ``e = K^-1 Q^SB`` moves the UAV's lever arms by
  ``O(1/k)``, tests/test_two_body.py; at the default stiffness the two models' accelerations agree to 1e-4):
  log-log slope -1 of the peak acceleration's and the release time's differences over ``k x 1 .. 64``;
* the hook-force limit: the min-time optimum's own hook force (the report, not the constraint rows) is above a
  tightened limit, the constrained optimum holds it and reports the record active; the two-body simulator's
  dynamic hook force (its own channels ``hook_X_N`` ... , not the phase's expressions) meets it within the
  ringing the mesh resolves;
* RK4's stability function ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`` evaluated here on the eigenvalues of a
  central-difference Jacobian of ``two_body_ode`` (NumPy), for the stability check's verdict.

The solves run on CasADi's virtual machine (``CATAPULT_COMPILE_NLP=0``, tests/conftest.py), Radau collocation.
"""

from __future__ import annotations

import numpy as np
import pytest

from catapult.model.attachment import quasi_static_state
from catapult.model.equilibrium import rest_equilibrium
from catapult.model.parameters import CatapultConfig, model_vector, with_values
from catapult.optimal_control import LaunchProblem, MultipleShooting, Objective, ProblemError, optimize
from catapult.optimal_control.guess import guess_durations
from catapult.optimal_control.layouts import TWO_BODY_POWERED_Z
from catapult.optimal_control.phases import signal_names
from catapult.optimal_control.stability import check_rk4_steps, stable_steps
from catapult.runtime.functions import load

N = 20
MIN_TIME = {Objective.TIME: 1.0, Objective.JERK: 1e-3}
_STIFFNESS = ("uav.hook_stiffness_Npm", "uav.hook_rotational_stiffness_Nmprad")


def test_a_bad_model_is_refused_naming_the_field() -> None:
    with pytest.raises(ProblemError, match="model = 'elastic'") as info:
        LaunchProblem(model="elastic")
    assert info.value.field == "model"


def test_the_two_body_problem_has_its_own_structure_and_the_uav_states() -> None:
    rigid, two = LaunchProblem(), LaunchProblem(model="two-body")
    assert rigid.structure != two.structure  # one NLP per model
    names = signal_names("powered", "two-body")
    assert set(TWO_BODY_POWERED_Z.names) <= set(names)
    assert set(signal_names("powered")) <= set(names)  # every rigid record reads the same names


def _rk4_growth(h: float, eigenvalues: np.ndarray) -> float:
    """The largest ``|R(h lambda)|`` over the modes (the free translations' ``lambda = 0``, ``R = 1``, left out)."""
    z = h * eigenvalues[np.abs(eigenvalues) > 1.0]
    return float(np.max(np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)))


@pytest.mark.slow  # the Jacobians (0.9 s)
def test_the_stability_check_covers_the_hook_modes() -> None:
    """One RK4 step per interval at N = 100 is unstable on the hook's modes (some ``|R(h lambda)| > 1``) and is
    refused; the steps :func:`stable_steps` chooses keep every ``|R(h lambda)| <= 1`` and pass."""
    config = CatapultConfig()
    problem = LaunchProblem(config, model="two-body")
    rest, p = rest_equilibrium(config), model_vector(config)
    x2 = quasi_static_state(rest.state, rest.u, p).state
    ode = load("two_body_ode")
    f = lambda x: np.asarray(ode(x, rest.u, p), dtype=float).ravel()  # noqa: E731
    step = 1e-6 * np.maximum(1.0, np.abs(x2))
    jac = np.column_stack([(f(x2 + d) - f(x2 - d)) / (2 * d[i]) for i, d in enumerate(np.diag(step))])
    eigenvalues = np.linalg.eigvals(jac)
    duration = guess_durations(problem)[0]
    assert _rk4_growth(duration / 100, eigenvalues) > 1.0
    with pytest.raises(ProblemError, match="the hook's") as info:
        check_rk4_steps(problem, MultipleShooting(N=100))
    assert info.value.field == "N"
    steps = stable_steps(problem, 100)
    assert _rk4_growth(duration / (100 * steps), eigenvalues) <= 1.0
    check_rk4_steps(problem, MultipleShooting(N=100, steps=steps))
    assert stable_steps(LaunchProblem(config), 100) == 1  # the rigid default keeps its one step


def _stiffer(config: CatapultConfig, factor: float) -> CatapultConfig:
    return with_values(config, {name: factor * getattr(config.uav, name.split(".")[1]) for name in _STIFFNESS})


@pytest.mark.slow  # five optimisations
def test_the_two_body_optimum_converges_to_the_rigid_one_as_one_over_the_stiffness() -> None:
    config = CatapultConfig()
    rigid = optimize(config, N=N, transcription="radau")
    factors = np.array([1.0, 4.0, 16.0, 64.0])
    peak, release = [], []
    for factor in factors:
        two = optimize(_stiffer(config, factor), N=N, transcription="radau", model="two-body")
        assert two.success, two.status
        peak.append(abs(two.peak_accel_mps2 - rigid.peak_accel_mps2))
        release.append(abs(two.release_time_s - rigid.release_time_s))
    for err in (peak, release):
        slope = np.polyfit(np.log(factors), np.log(err), 1)[0]
        # measured -0.98 and -1.00 (differences 9.7e-5 m/s^2 and 3.6e-4 s at k x 1)
        assert slope == pytest.approx(-1.0, abs=0.1), (slope, err)
    # at the default stiffness the optima agree as the models do (1e-4 of the peak acceleration's 14 m/s^2)
    assert peak[0] < 1e-4 * rigid.peak_accel_mps2


@pytest.mark.slow  # two optimisations and a two-body launch
def test_a_tight_hook_force_limit_binds_on_the_dynamic_force_and_holds_in_simulation() -> None:
    limit = 60.0
    free = optimize(CatapultConfig(), N=N, transcription="radau", model="two-body", objective=MIN_TIME)
    assert float(np.max(free.profile.hook_force_N)) > limit * 1.1  # the free optimum pulls 74 N
    tight = optimize(with_values(CatapultConfig(), {"uav.max_hook_force_N": limit}), N=N, transcription="radau",
                     model="two-body", objective=MIN_TIME)
    assert tight.success, tight.status
    assert "hook_force" in {a.name for a in tight.active}
    assert float(np.max(tight.profile.hook_force_N)) == pytest.approx(limit, rel=1e-6)
    check = tight.verify()  # the plan's own model by default
    assert check.result.model.value == "two-body"
    a = check.result.attached
    simulated = float(np.max(np.sqrt(a["hook_X_N"] ** 2 + a["hook_Y_N"] ** 2 + a["hook_Z_N"] ** 2)))
    hook = [c for c in check.checks if c.name == "hook_force"]
    assert hook[0].value == pytest.approx(simulated**2, rel=1e-9)  # verify() reads the dynamic force
    # The thrust's kinks between intervals ring the hook at 83 Hz, which N = 20 (24 ms intervals) does not
    # resolve: measured 60.86 N in simulation, 1.4 % over the limit.
    assert simulated <= limit * 1.02


@pytest.mark.slow  # an optimisation and a two-body launch
def test_cli_optimizes_on_the_two_body_model(capsys: pytest.CaptureFixture[str]) -> None:
    """``catapult optimize --model two-body``: Radau with IPOPT by default, the plan verified on the two-body
    model; its optimum is the rigid one's to 1e-4 (the models agree so at the default stiffness)."""
    import json

    from catapult.cli import main

    assert main(["optimize", "--model", "two-body", "-N", str(N), "--json", "--no-progress"]) == 0
    reply = json.loads(capsys.readouterr().out)
    assert reply["model"] == "two-body" and reply["success"]
    assert "radau" in reply["transcription"].lower() and "ipopt" in reply["solver"].lower()
    rigid = optimize(CatapultConfig(), N=N, transcription="radau")
    assert reply["peak_accel_mps2"] == pytest.approx(rigid.peak_accel_mps2, rel=1e-4)
    assert reply["verification"]["outcome"] == "stopped"
