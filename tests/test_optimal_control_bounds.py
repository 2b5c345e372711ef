"""The reachability bound of catapult.model.point_mass, and the InfeasibleTarget pre-check.

Independent answers: SciPy's adaptive integration of the point-mass law m v dv/dx = min(F_max, P_max/v) + T
(a different method from the closed form), and the optimiser itself reaching a target just below the bound
on a catapult where only the force and the power limits bind. The stoppable-speed bound (the braking phase
included) against SciPy's quadrature of dx/dv on both phases with Brent's root, and against the closed form of a
force-limited launch braked at a constant force.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from catapult.model.parameters import CatapultConfig, with_values
from catapult.optimal_control import (
    DirectCollocation,
    InfeasibleTarget,
    LaunchOptimizer,
    LaunchProblem,
    Objective,
    distance_to_reach,
    optimize,
    reachable_speed_bound,
    stoppable_speed_bound,
)


def _numeric_bound(config: CatapultConfig) -> float:
    """Speed at the end of the powered length by integrating d(v^2/2)/dx = a(v) with an RK45 of tight tolerances."""
    mass = config.cart.mass_kg + config.uav.mass_kg
    force, power, thrust = config.motor.max_force_N, config.motor.max_power_W, config.launch.uav_thrust_N

    def rhs(_x: float, e: np.ndarray) -> np.ndarray:  # e = v^2 / 2, smooth through v = 0
        v = math.sqrt(max(2.0 * e[0], 0.0))
        motor = force if v * force <= power else power / v
        return np.array([(motor + thrust) / mass])

    sol = solve_ivp(rhs, (0.0, config.track.powered_length_m), [0.0], rtol=1e-12, atol=1e-12, method="DOP853")
    return math.sqrt(2.0 * sol.y[0, -1])


@pytest.mark.parametrize("values", [
    {"launch.uav_thrust_N": 0.0},                                   # pure cube law beyond v* = 15 m/s
    {},                                                             # defaults: with the UAV's thrust
    {"motor.max_power_W": 2000.0, "launch.uav_thrust_N": 12.0},     # power-limited most of the way
    {"motor.max_power_W": 1e6},                                     # never power-limited: sqrt(2 F L / m)
])
def test_bound_matches_numerical_integration(values: dict) -> None:
    config = with_values(CatapultConfig(), values)
    # Reference: SciPy DOP853 at rtol 1e-12 on the same ODE; the kink at v* limits it to ~1e-9 relative.
    assert reachable_speed_bound(config) == pytest.approx(_numeric_bound(config), rel=1e-8)


def test_bound_is_the_inverse_of_the_distance() -> None:
    config = CatapultConfig()
    bound = reachable_speed_bound(config)
    # distance_to_reach is the closed-form x(v); inverting it must give back the powered length (bisection
    # to machine precision).
    assert distance_to_reach(config, bound) == pytest.approx(config.track.powered_length_m, rel=1e-12)


def _numeric_stoppable(config: CatapultConfig) -> float:
    """The largest release speed v with x_release(v) + x_braking(v) = L_p + L_b, both distances by SciPy's
    adaptive quadrature of dx/dv (m v / (min(F_max, P_max / v) + T) powered, m_c v / (B_max - m_c g_x) braking,
    level base here) and the speed by Brent's method; capped by the powered-only bound."""
    mass, cart = config.cart.mass_kg + config.uav.mass_kg, config.cart.mass_kg
    force, power, thrust = config.motor.max_force_N, config.motor.max_power_W, config.launch.uav_thrust_N
    brake, track = config.motor.max_brake_force_N, config.track.powered_length_m + config.track.braking_length_m

    def release(v: float) -> float:
        kink = min(v, power / force)
        pieces = [(0.0, kink), (kink, v)] if v > kink else [(0.0, v)]
        return sum(quad(lambda u: mass * u / (min(force, power / max(u, 1e-300)) + thrust), a, b,
                        epsabs=1e-14, epsrel=1e-13)[0] for a, b in pieces)

    def room(v: float) -> float:
        return track - release(v) - quad(lambda u: cart * u / brake, 0.0, v, epsabs=1e-14, epsrel=1e-13)[0]

    top = _numeric_bound(config)
    return top if room(top) >= 0 else brentq(room, 1e-6, top, xtol=1e-13, rtol=1e-14)


@pytest.mark.parametrize("values", [
    {},                                                             # defaults: the brake binds (27.2 < 28.4 m/s)
    {"track.braking_length_m": 1.5},                                # a short braking section: the brake binds
    {"motor.max_brake_force_N": 60.0, "launch.brake_force_N": 60.0,  # a weak brake, cube law while powered
     "launch.uav_thrust_N": 0.0},
])
def test_stoppable_bound_matches_quadrature(values: dict) -> None:
    config = with_values(CatapultConfig(), values)
    # Reference: SciPy quad (rtol 1e-13) on each phase's dx/dv and brentq; the quadrature's kink at v* and the
    # root's tolerance leave ~1e-10 relative.
    assert stoppable_speed_bound(config) == pytest.approx(_numeric_stoppable(config), rel=1e-8)
    assert stoppable_speed_bound(config) <= reachable_speed_bound(config) * (1 + 1e-15)


def test_stoppable_bound_of_constant_forces() -> None:
    # Force-limited launch (P_max huge, T = 0, level) at F, braked at B: m v^2 / (2 F) + m_c v^2 / (2 B) = L_p + L_b,
    # so v = sqrt(2 (L_p + L_b) / (m / F + m_c / B)), when the release m v^2 / (2 F) lies within L_p (exact).
    config = with_values(CatapultConfig(), {"motor.max_power_W": 1e7, "launch.uav_thrust_N": 0.0,
                                            "track.braking_length_m": 1.0, "motor.max_brake_force_N": 100.0,
                                            "launch.brake_force_N": 100.0})
    mass, cart = config.cart.mass_kg + config.uav.mass_kg, config.cart.mass_kg
    force, brake = config.motor.max_force_N, config.motor.max_brake_force_N
    track = config.track.powered_length_m + config.track.braking_length_m
    v = math.sqrt(2.0 * track / (mass / force + cart / brake))
    assert mass * v**2 / (2 * force) < config.track.powered_length_m  # the case's premise
    assert stoppable_speed_bound(config) == pytest.approx(v, rel=1e-12)  # bisection to machine precision


def test_stoppable_bound_is_zero_when_the_brake_cannot_hold_the_cart() -> None:
    # On a base sloping down by theta the cart alone needs B > m_c g sin(theta) to decelerate at all (Newton).
    theta = -0.2
    config = with_values(CatapultConfig(), {"track.base_inclination_rad": theta})
    weight = config.cart.mass_kg * config.environment.gravity_mps2 * math.sin(-theta)
    held = with_values(config, {"motor.max_brake_force_N": 0.9 * weight, "launch.brake_force_N": 0.5 * weight})
    assert stoppable_speed_bound(held) == 0.0
    brakes = with_values(config, {"motor.max_brake_force_N": 1.1 * weight, "launch.brake_force_N": 0.5 * weight})
    assert stoppable_speed_bound(brakes) > 0.0


def test_target_above_the_bound_is_rejected_with_both_numbers() -> None:
    # With the braking phase (the default) the bound is the stoppable speed's, below the powered length's alone; a
    # target between the two is refused before solving, as the sweep records it unreachable.
    config = CatapultConfig()
    bound = stoppable_speed_bound(config)
    assert bound < reachable_speed_bound(config)
    target = 0.5 * (bound + reachable_speed_bound(config))
    with pytest.raises(InfeasibleTarget) as info:
        optimize(config, target_speed=target, N=10)
    assert info.value.target_speed_mps == pytest.approx(target)
    assert info.value.bound_mps == pytest.approx(bound) and info.value.braking
    message = str(info.value)
    assert f"{target:.6g}" in message and f"{bound:.6g}" in message and "motor.max_brake_force_N" in message
    # without it, the powered length's bound
    with pytest.raises(InfeasibleTarget) as info:
        optimize(config, target_speed=reachable_speed_bound(config) + 1.0, N=10, braking=False)
    assert info.value.bound_mps == pytest.approx(reachable_speed_bound(config)) and not info.value.braking


@pytest.mark.slow
def test_target_just_below_the_bound_is_solved() -> None:
    # Only the force and power limits bind: no drag, no UAV thrust (so the bound is exact), thrust through the
    # centre of mass (no pitch), every other limit loose. At 99.5 % of the bound the release must use nearly
    # the whole track at full force, then full power.
    config = with_values(CatapultConfig(), {
        "cart.motor_z_m": 0.0, "uav.cg_z_m": 0.0, "uav.hook_z_m": 0.0, "launch.uav_thrust_N": 0.0,
        "environment.air_density_kgpm3": 0.0, "motor.max_slew_Nps": 1e7, "uav.max_hook_force_N": 1e5,
        "uav.max_longitudinal_accel_g": 100.0, "motor.max_power_W": 3000.0, "motor.max_brake_force_N": 1000.0,
        "track.braking_length_m": 20.0})
    bound = reachable_speed_bound(config)
    problem = LaunchProblem(config, target_speed_mps=0.995 * bound, objective=Objective.TIME,
                            thrust_starts_at_zero=False)
    result = LaunchOptimizer(problem, DirectCollocation(N=20)).solve()
    assert result.success
    assert result.release_speed_mps == pytest.approx(0.995 * bound, rel=1e-8)
    assert result.release_position_m <= config.track.powered_length_m + 1e-6
    # Both limits are active: full force at the start, full power at the end.
    assert {"max_force", "power"} <= {k.value for k in result.active_kinds}
