"""The point-mass launch model (:mod:`catapult.model.point_mass`) against hand-computed kinematics.

References: uniform acceleration from rest, ``v^2 = 2 a L``; Newton's second law along an incline,
``m a = F + T - m g sin(theta)``; the cart alone braking, ``a = -(B / m_cart + g sin(theta))``.
"""

from __future__ import annotations

import math

import pytest

from catapult.model.parameters import CatapultConfig, with_values
from catapult.model.point_mass import PointMassLaunch


def test_constant_acceleration_reaches_the_speed_over_the_length() -> None:
    a = PointMassLaunch.constant_acceleration(15.0, 8.0)
    assert math.sqrt(2.0 * a * 8.0) == pytest.approx(15.0, rel=1e-15)  # v^2 = 2 a L


def test_forces_along_an_incline() -> None:
    theta = -0.05  # base sloping down: gravity helps
    config = with_values(CatapultConfig(), {"track.base_inclination_rad": theta})
    pair = PointMassLaunch.from_config(config, uav_thrust_N=5.0)
    m = config.cart.mass_kg + config.uav.mass_kg
    g = config.environment.gravity_mps2
    expected = (config.motor.max_force_N + 5.0 - m * g * math.sin(theta)) / m  # m a = F + T - m g sin(theta)
    assert pair.saturated_acceleration(5.0) == pytest.approx(expected, rel=1e-14)
    assert pair.acceleration_of(1e9, 5.0) == pytest.approx(expected, rel=1e-14)  # clipped at F_max
    assert pair.helping_force_N == pytest.approx(5.0 - m * g * math.sin(theta), rel=1e-14)
    brake = 200.0
    assert pair.cart_braking_deceleration(brake) == pytest.approx(
        brake / config.cart.mass_kg + g * math.sin(theta), rel=1e-14)


def test_force_limited_bound_is_the_constant_force_speed() -> None:
    # With P_max large the motor is force-limited all the way: v = sqrt(2 (F + T) L / m).
    config = with_values(CatapultConfig(), {"motor.max_power_W": 1e7})
    pair = PointMassLaunch.from_config(config)
    m, f, t = pair.mass_kg, config.motor.max_force_N, config.launch.uav_thrust_N
    length = config.track.powered_length_m
    assert pair.reachable_speed(length) == pytest.approx(math.sqrt(2.0 * (f + t) * length / m), rel=1e-14)
