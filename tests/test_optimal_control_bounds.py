"""The reachability bound of catapult.model.point_mass, and the InfeasibleTarget pre-check.

Independent answers: SciPy's adaptive integration of the point-mass law m v dv/dx = min(F_max, P_max/v) + T
(a different method from the closed form), and the optimiser itself reaching a target just below the bound
on a catapult where only the force and the power limits bind.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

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


def test_target_above_the_bound_is_rejected_with_both_numbers() -> None:
    config = CatapultConfig()
    bound = reachable_speed_bound(config)
    target = bound + 1.0
    with pytest.raises(InfeasibleTarget) as info:
        optimize(config, target_speed=target, N=10)
    assert info.value.target_speed_mps == pytest.approx(target)
    assert info.value.bound_mps == pytest.approx(bound)
    message = str(info.value)
    assert f"{target:.6g}" in message and f"{bound:.6g}" in message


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
