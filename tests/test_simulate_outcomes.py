"""Outcomes of a launch that the summary and the exit code must not hide (catapult/simulate)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from catapult.model import parameters as pm
from catapult.model.profiles import ProfileTable
from catapult.simulate import EventKind, simulate_launch


@pytest.mark.slow  # 0.5-2 s: default suite budget
def test_uav_released_too_slow_comes_down_and_the_launch_fails() -> None:
    # Released at 12 m/s the default UAV's lift (C_L0 = 0.25, level mount) is about 7.6 N, far below its
    # 19.6 N weight (1/2 rho v^2 S C_L), so with neutral controls (pitch-hold gains zero) it must sink to the
    # ground: exit 1, not a success. On its way down it first lands on the cart coasting beneath it, the failure
    # reported (the earlier one).
    config = pm.with_values(pm.CatapultConfig(), {"launch.release": "speed", "launch.release_speed_mps": 12.0,
                                                  "uav.pitch_hold_kp": 0.0, "uav.pitch_hold_kq_s": 0.0})
    result = simulate_launch(config)
    assert result.summary["uav_outcome"] == "cart_contact"
    assert result.event(EventKind.UAV_GROUND) is not None
    assert result.exit_code == 1


def test_driving_backwards_leaves_the_track() -> None:
    # A negative thrust pushes the cart back: it must stop at the start of the rails, one container spacing
    # behind its rest position, x_m = -cart.container_x_m.
    result = simulate_launch(profile=ProfileTable("time_s", "thrust_N", [0.0, 1.0], [-10.0, -10.0]))
    event = result.event(EventKind.TRACK_START)
    assert event is not None
    assert event.position_m == pytest.approx(-pm.CatapultConfig().cart.container_x_m, abs=1e-6)
    assert result.summary["outcome"] == "left_track" and result.exit_code == 1


def test_inclined_launch_starts_at_the_start_of_the_rails() -> None:
    # With the cart at x_m = 0 at rest, constant acceleration a releases at x_m = L after sqrt(2 L / a).
    config = pm.with_values(pm.CatapultConfig(), {"track.base_inclination_rad": 0.1})
    result = simulate_launch(config, integrator="rk")
    expected = math.sqrt(2 * config.track.powered_length_m / config.launch.acceleration_mps2)
    assert result.summary["release_time_s"] == pytest.approx(expected, abs=1e-8)


@pytest.mark.slow
def test_peak_accelerations_are_those_of_the_launch_not_the_brake() -> None:
    # Released on the hook force, the pair brakes attached only at the instant of release; the launch
    # peak is the commanded constant acceleration (to the integrator's tolerance) and the thrust stays
    # below the brake force.
    config = pm.with_values(pm.CatapultConfig(), {"launch.release": "hook_force"})
    s = simulate_launch(config).summary
    assert s["peak_accel_g"] == pytest.approx(config.launch.acceleration_mps2 / config.environment.gravity_mps2,
                                              rel=1e-6)
    assert s["max_thrust_N"] < config.launch.brake_force_N
    assert np.isfinite(s["uav_peak_accel_g"]) and s["uav_peak_accel_g"] >= s["peak_accel_g"] * 0.9
