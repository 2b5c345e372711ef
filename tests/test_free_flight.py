"""Free flight of the exported bodies after release, ``cart_alone_ode`` and ``uav_ode``, against the laws.

With the air, the motor and the propeller switched off and the cart lifted metres above its rails (the
levitation force decays as ``exp(-h / lambda)`` with ``lambda`` ~ 15 mm, so it is ~1e-27 of the weight there),
the only load is gravity at the centre of mass. The references are the momentum and angular-momentum laws,
evaluated here independently of the code under test, from the parameters and the paper's rotation (5.5)
(scipy's ``ZYX`` sequence for yaw, pitch, roll):

* the centre of mass moves on the ballistic parabola ``r(t) = r0 + v0 t + g t^2 / 2`` (momentum law);
* the angular momentum about the centre of mass, in the inertial frame, is constant (no torque about it);
* the rotational kinetic energy ``Omega . I Omega / 2`` is constant (torque-free rigid body).

The trajectory itself comes from ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-11), not from the toolkit's
integrators. Tolerances: 1e-8 relative, from the integration error at rtol 1e-11 over a few hundred steps and the
residual levitation and aerodynamic loads (< 1e-10 N).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from catapult.model.parameters import CatapultConfig, model_vector, with_values
from catapult.runtime.functions import load

#: Air off (the range requires a wing area > 0: 1e-12 m^2 leaves < 1e-9 N at 20 m/s), damping off (the
#: per-container damping law does not decay with the gap; see the module note), propeller and motor off.
QUIET = {"cart.drag_area_m2": 0.0, "uav.wing_area_m2": 1e-12, "levitation.vertical_damping_Nspm": 0.0,
         "levitation.lateral_damping_Nspm": 0.0}
DURATION_S = 0.5


def inertia_tensor(xx: float, yy: float, zz: float, xy: float, xz: float, yz: float) -> np.ndarray:
    """The inertia tensor with the contract's sign convention (products enter with a minus sign, as in (6.4))."""
    return np.array([[xx, -xy, -xz], [-xy, yy, -yz], [-xz, -yz, zz]])


def body_to_f(state: np.ndarray) -> np.ndarray:
    """R such that ``v_f = R v_body`` on a level base (m = f), from roll, pitch, yaw of the state."""
    phi, theta, psi = state[3:6]
    return Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()


def fly(name: str, u: list[float], x0: np.ndarray, p: np.ndarray):
    f = load(name)
    return solve_ivp(lambda _t, x: np.array(f(x, u, p)).ravel(), (0.0, DURATION_S), x0, method="DOP853",
                     rtol=1e-11, atol=1e-11, dense_output=False, t_eval=np.linspace(0.0, DURATION_S, 9))


def check_free_flight(solution, inertia: np.ndarray, gravity: float) -> None:
    assert solution.success, solution.message
    x0 = solution.y[:, 0]
    r0, v0 = x0[0:3], body_to_f(x0) @ x0[6:9]
    h0 = body_to_f(x0) @ inertia @ x0[9:12]
    t0 = 0.5 * x0[9:12] @ inertia @ x0[9:12]
    for t, x in zip(solution.t, solution.y.T, strict=True):
        ballistic = r0 + v0 * t + 0.5 * np.array([0.0, 0.0, gravity]) * t**2  # z down: gravity along +z_f
        np.testing.assert_allclose(x[0:3], ballistic, rtol=0, atol=1e-8 * (1 + np.linalg.norm(ballistic)))
        np.testing.assert_allclose(body_to_f(x) @ x[6:9], v0 + np.array([0, 0, gravity]) * t, rtol=0, atol=1e-8)
        h = body_to_f(x) @ inertia @ x[9:12]
        np.testing.assert_allclose(h, h0, rtol=0, atol=1e-8 * np.linalg.norm(h0))
        assert 0.5 * x[9:12] @ inertia @ x[9:12] == pytest.approx(t0, rel=1e-8)


@pytest.fixture(scope="module")
def config() -> CatapultConfig:
    return with_values(CatapultConfig(), QUIET)


def test_cart_alone_flies_ballistically_and_torque_free(config: CatapultConfig) -> None:
    c = config.cart
    inertia = inertia_tensor(c.inertia_xx_kgm2, c.inertia_yy_kgm2, c.inertia_zz_kgm2, c.inertia_xy_kgm2,
                             c.inertia_xz_kgm2, c.inertia_yz_kgm2)
    # Three metres above the rails (1.8 m after 0.5 s of fall), tumbling about all three axes (pitch stays
    # well inside +-90 deg).
    x0 = np.array([2.0, 0.01, -3.0, 0.05, -0.03, 0.02, 12.0, 0.3, -0.5, 0.7, -0.4, 0.5])
    check_free_flight(fly("cart_alone_ode", [0.0], x0, np.array(model_vector(config))), inertia,
                      config.environment.gravity_mps2)


def test_uav_flies_ballistically_and_torque_free(config: CatapultConfig) -> None:
    b = config.uav
    inertia = inertia_tensor(b.inertia_xx_kgm2, b.inertia_yy_kgm2, b.inertia_zz_kgm2, 0.0, b.inertia_xz_kgm2, 0.0)
    x0 = np.array([8.0, 0.0, -0.3, 0.02, 0.05, -0.01, 15.0, 0.2, 0.4, 0.6, 0.8, -0.5])
    check_free_flight(fly("uav_ode", [0.0], x0, np.array(model_vector(config))), inertia,
                      config.environment.gravity_mps2)
