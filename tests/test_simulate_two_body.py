"""The launch with the two-body model (``simulate_launch(model="two-body")``, ``catapult simulate --model``).

References: the constant-acceleration kinematics ``v = sqrt(2 a L)`` (the motor holds the cart's along-track
acceleration in both models); the one-body model's hook wrench (``attachment_wrench``, the paper's formulation)
which the hook's load settles to once its oscillation has decayed (``exp(-zeta omega t)``, ``zeta = 0.1``,
``omega ~ 2 pi 50 Hz``: 1e-7 after 0.5 s); the UAV's weight, which the hook carries at rest.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from catapult.cli import main
from catapult.contract.model import STATE
from catapult.contract.schema import STANDARD_GRAVITY_MPS2
from catapult.model.parameters import CatapultConfig
from catapult.simulate import SUMMARY_KEYS, InputRejected, simulate_launch
from catapult.simulate.result import LaunchResult

_N = STATE.size


@pytest.fixture(scope="module")
def two_body() -> LaunchResult:
    return simulate_launch(model="two-body")


@pytest.fixture(scope="module")
def rigid() -> LaunchResult:
    return simulate_launch()


@pytest.mark.slow  # the first two-body launch on a machine compiles its segment (about 5 s)
def test_both_models_release_at_the_constant_acceleration_speed(two_body: LaunchResult, rigid: LaunchResult) -> None:
    config = CatapultConfig()
    expected = math.sqrt(2.0 * config.launch.acceleration_mps2 * config.track.powered_length_m)
    for result in (two_body, rigid):
        assert result.summary["release_speed_mps"] == pytest.approx(expected, rel=1e-6)
        assert result.summary["outcome"] == "stopped" and result.summary["uav_outcome"] == "flying"
    assert two_body.summary["model"] == "two-body" and rigid.summary["model"] == "rigid"


@pytest.mark.slow
def test_the_hook_load_settles_to_the_one_body_models(two_body: LaunchResult) -> None:
    """Late in the powered section, the hook's start-up ringing long decayed, the hook's wrench is the one-body
    model's at the same state and inputs up to the dynamic amplification of a base-excited oscillator: the pair's
    heave and pitch modes (5.4, 7.1 Hz) still swing the load by a few newtons, and the hook (about 50 Hz) follows
    them with the extra share (f / f_hook)^2 / (1 - (f / f_hook)^2) of the swing, 2 % at 7.1 Hz, plus the
    quasi-static 1/k (1e-4 of the load)."""
    a = two_body.attached
    late = (a.t > 0.8) & (a.t < two_body.summary["release_time_s"] - 0.01)
    assert late.sum() > 100
    ratio = (7.1 / 50.0) ** 2
    for axis in ("X_N", "Y_N", "Z_N"):
        rigid = a[f"hook_rigid_{axis}"][late]
        swing = rigid.max() - rigid.min()
        departure = np.abs(a[f"hook_{axis}"][late] - rigid).max()
        assert departure <= ratio / (1 - ratio) * swing + 1e-4 * 31.0, (axis, departure, swing)
    # Early on the hook rings: it departs from the quasi-static load by several newtons.
    assert two_body.summary["hook_force_overshoot_N"] > 1.0


@pytest.mark.slow
def test_the_hook_carries_the_uav_weight_at_rest(two_body: LaunchResult) -> None:
    """At t = 0 (rest, propeller off) the hook holds the UAV up: Z = -m g in axes c (z down), X = 0."""
    a = two_body.attached
    weight = CatapultConfig().uav.mass_kg * STANDARD_GRAVITY_MPS2
    pitch = a["uav_theta_rad"][0]
    assert a["hook_Z_N"][0] == pytest.approx(-weight * math.cos(pitch), rel=1e-6)
    assert abs(a["hook_X_N"][0]) < 1e-6 * weight + weight * abs(math.sin(pitch))
    # The deflection under the weight is m g / k (0.1 mm at the default stiffness), downwards (z_c).
    k = CatapultConfig().uav.hook_stiffness_Npm
    assert a["hook_dz_m"][0] == pytest.approx(weight / k, rel=1e-3)


@pytest.mark.slow
def test_the_uav_flies_on_from_its_own_state_at_the_hook_opening(two_body: LaunchResult) -> None:
    """The release opens the hook: the UAV's free flight starts from the UAV part of the two-body state, and the
    cart's run from the cart part (no re-projection onto the rigid attachment)."""
    assert two_body.uav is not None and two_body.cart is not None
    np.testing.assert_array_equal(two_body.uav.x[0], two_body.attached.x[-1, _N:])
    np.testing.assert_array_equal(two_body.cart.x[0], two_body.attached.x[-1, :_N])
    summary = two_body.summary
    for key in ("hook_force_at_release_N", "hook_energy_at_release_J", "hook_speed_at_release_mps",
                "uav_max_deflection_m", "uav_max_rotation_rad"):
        assert isinstance(summary[key], float) and summary[key] >= 0.0, key
    # The hook's energy at release is 1/2 k |d|^2 + 1/2 k_r |theta|^2 of the deflection there (the summary
    # against the deflection channels).
    a, config = two_body.attached, CatapultConfig()
    d = np.array([a[f"hook_d{axis}_m"][-1] for axis in "xyz"])
    theta = np.array([a[f"hook_theta{axis}_rad"][-1] for axis in "xyz"])
    energy = 0.5 * (config.uav.hook_stiffness_Npm * d @ d + config.uav.hook_rotational_stiffness_Nmprad * theta @ theta)
    assert summary["hook_energy_at_release_J"] == pytest.approx(energy, rel=1e-9)


@pytest.mark.slow
def test_rigid_summary_has_the_hook_peak_and_no_two_body_figures(rigid: LaunchResult) -> None:
    summary = rigid.summary
    assert tuple(summary) == SUMMARY_KEYS
    hook = rigid.attached.attachment_wrench[:, 0:3]
    assert summary["hook_peak_force_N"] == pytest.approx(float(np.linalg.norm(hook, axis=1).max()), rel=1e-12)
    assert summary["hook_force_overshoot_N"] is None and summary["uav_max_deflection_m"] is None


def test_an_unknown_model_is_refused_naming_the_field() -> None:
    with pytest.raises(InputRejected, match="model"):
        simulate_launch(model="elastic")


def test_cli_refuses_an_unknown_model(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--model", "elastic", "--json"]) == 2
    captured = capsys.readouterr()
    assert json.loads(captured.out)["exit_code"] == 2
    assert "--model" in captured.err and "two-body" in captured.err


@pytest.mark.slow
def test_cli_simulates_the_two_body_model(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--model", "two-body", "--json", "--no-progress"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert tuple(summary) == SUMMARY_KEYS
    assert summary["model"] == "two-body" and summary["hook_peak_force_N"] > summary["hook_force_at_release_N"]


@pytest.mark.slow  # an optimisation and two launches
def test_an_optimal_plan_is_verified_on_the_two_body_model() -> None:
    """``OptimalLaunch.verify(model="two-body")``: the plan (optimised on the rigid model) flown with the hook's
    dynamics; the release speed is the rigid verification's (the motor holds the cart's acceleration in both)
    and the hook-force check reads the two-body hook's largest force."""
    from catapult.optimal_control import optimize
    from catapult.optimal_control.problem import ConstraintKind

    best = optimize(target_speed=14.0, N=12, transcription="radau")
    rigid, two = best.verify(), best.verify(model="two-body")
    assert two.result.model.value == "two-body" and rigid.result.model.value == "rigid"
    assert two.release_speed_mps == pytest.approx(rigid.release_speed_mps, rel=1e-5)
    hook = [c for c in two.checks if c.kind is ConstraintKind.HOOK_FORCE]
    assert len(hook) == 1
    # the hook-force record bounds the squared norm [N^2] (constraints.BUILTIN_CONSTRAINTS)
    assert hook[0].value == pytest.approx(two.result.summary["hook_peak_force_N"] ** 2, rel=1e-9)
