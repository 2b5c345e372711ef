"""The decoupled catapult of the analytic optimal-control tests, and a check of its premise.

Imported by the other ``test_optimal_control_*`` modules (pytest puts ``tests/`` on the path).
"""

from __future__ import annotations

import numpy as np
import pytest

from catapult.model.equilibrium import initial_state
from catapult.model.parameters import CatapultConfig, with_values
from catapult.optimal_control.phases import powered_phase
from catapult.optimal_control.problem import LaunchProblem

#: The pitch coupling removed: thrust line and UAV centre of mass through the cart's centre of mass (the pole),
#: no UAV thrust, no air (no drag, no lift). The along-track dynamics are then exactly m a = F (m = cart + UAV),
#: which gives the analytic answers. The limits not under test are loosened.
DECOUPLED = {
    "cart.motor_z_m": 0.0,
    "uav.cg_z_m": 0.0,
    "uav.hook_z_m": 0.0,
    "launch.uav_thrust_N": 0.0,
    "environment.air_density_kgpm3": 0.0,
    "motor.max_power_W": 1e7,
    "motor.max_slew_Nps": 1e7,
    "uav.max_hook_force_N": 1e5,
    "uav.max_longitudinal_accel_g": 100.0,
}


def decoupled(values: dict | None = None) -> CatapultConfig:
    """The decoupled catapult (:data:`DECOUPLED`) with further ``{"group.key": value}`` changes."""
    return with_values(CatapultConfig(), {**DECOUPLED, **(values or {})})


@pytest.mark.parametrize("thrust", [0.0, 84.375, 400.0])
def test_decoupled_catapult_accelerates_as_a_point_mass(thrust: float) -> None:
    # Premise of the analytic tests: at the rest state, moving at any speed, the along-track acceleration is
    # F / m to rounding and the pitch and heave accelerations vanish (exact identities of the model when the
    # thrust passes through the centre of mass and there is no air).
    config = decoupled()
    problem = LaunchProblem(config)
    x = initial_state(config).copy()
    x[0], x[6] = 3.0, 12.0  # somewhere along the track, moving
    z = np.append(x, thrust)
    phase = powered_phase()
    report = phase.report(z, [0.0], problem.parameters())
    mass = config.cart.mass_kg + config.uav.mass_kg
    assert float(report[2]) == pytest.approx(thrust / mass, abs=1e-9)
    xdot = np.array(phase.rhs(z, [0.0], problem.parameters())).ravel()
    assert abs(xdot[8]) < 1e-9 and abs(xdot[10]) < 1e-9  # W-dot, Q-dot
